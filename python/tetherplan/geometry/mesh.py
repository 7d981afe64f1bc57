"""Triangle meshes: read from files (trimesh) or given as arrays, their
convex hulls, and mesh paths as URDFs write them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import TaskError
from .bounds import MAX_SIZE, coordinate_problem
from ..interrupts import import_trimesh


def load_mesh(source, scale=(1.0, 1.0, 1.0)):
    """(vertices, triangles) from a mesh file (STL/OBJ/... via trimesh) or a
    (vertices, faces) pair. A file that cannot be read, or whose mesh is
    empty, non-finite, out of the work cell's scale or flat (fewer than 4
    vertices not in one plane, no volume), raises TaskError naming the file
    and the defect; arrays with such defects raise ValueError."""
    if isinstance(source, (str, Path)):
        trimesh = import_trimesh()

        path = Path(source)
        if not path.is_file():
            raise TaskError(f"{path}: mesh file not found")
        try:
            if path.stat().st_size == 0:
                raise TaskError(f"{path}: the mesh file is empty")
            # Read as stored first (process=False keeps NaN vertices, so
            # that they are reported rather than silently dropped), then as
            # used: merged and cleaned by trimesh.
            raw = trimesh.load(str(path), force="mesh", process=False)
            problem = mesh_problem(np.asarray(raw.vertices, float), np.asarray(raw.faces, np.int64), scale)
            if problem:
                raise TaskError(f"{path}: {problem}")
            mesh = trimesh.load(str(path), force="mesh")
        except TaskError:
            raise
        except Exception as exc:  # trimesh raises many types for bad files
            raise TaskError(f"{path}: cannot read mesh ({path.suffix or 'no suffix'}): "
                            f"{type(exc).__name__}: {exc}") from None
        vertices, faces = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32)
        return vertices * np.asarray(scale, float), faces
    vertices, faces = source
    vertices = np.asarray(vertices, float)
    faces = np.asarray(faces)
    problem = mesh_problem(vertices, faces, scale)
    if problem:
        raise ValueError(f"mesh: {problem}")
    return vertices * np.asarray(scale, float), faces.astype(np.int32)


def mesh_problem(vertices, faces, scale=(1.0, 1.0, 1.0)) -> str | None:
    """What makes a mesh unusable as a solid, or None."""
    vertices = np.asarray(vertices, float)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) == 0:
        return f"no mesh could be read from it: no vertices (got an array of shape {vertices.shape})"
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        return (f"vertex {int(np.argmax(bad))} is not finite ({vertices[int(np.argmax(bad))].tolist()}); "
                f"{int(bad.sum())} of {len(vertices)} vertices are NaN or inf")
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        return f"the mesh has no triangles (expected an (M, 3) array of vertex indices, got shape {faces.shape})"
    if faces.dtype.kind not in "iu" or faces.min() < 0 or faces.max() >= len(vertices):
        return f"triangle vertex indices must be integers in [0, {len(vertices) - 1}]"
    scaled = vertices * np.asarray(scale, float)
    problem = coordinate_problem(scaled)
    if problem:
        return f"vertices: {problem}"
    if len(np.unique(scaled, axis=0)) < 4:
        return f"degenerate: {len(np.unique(scaled, axis=0))} distinct vertices, a solid needs at least 4 not in one plane"
    centred = scaled - scaled.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    if sv[2] <= 1e-9 * max(sv[0], 1e-300):
        return "degenerate: all vertices lie in one plane (or on one line), the mesh has no volume"
    extent = scaled.max(axis=0) - scaled.min(axis=0)
    if float(extent.max()) > MAX_SIZE:
        return f"the mesh is {float(extent.max()):.6g} m across, over the limit of {MAX_SIZE:g} m"
    return None


def convex_hull(vertices, faces):
    trimesh = import_trimesh()

    hull = trimesh.Trimesh(vertices=vertices, faces=faces, process=False).convex_hull
    return np.asarray(hull.vertices, float), np.asarray(hull.faces, np.int32)


def resolve_mesh_path(filename: str, urdf_path: str) -> Path:
    if filename.startswith("file://"):
        filename = filename[len("file://"):]
    if filename.startswith("package://"):
        # Without a ROS package index, package:// is taken relative to the URDF.
        filename = filename[len("package://"):]
    path = Path(filename)
    return path if path.is_absolute() else Path(urdf_path).parent / path
