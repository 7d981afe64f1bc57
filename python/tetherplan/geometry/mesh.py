"""Triangle meshes: read from files (trimesh) or given as arrays, their
convex hulls, and mesh paths as URDFs write them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import TaskError


def load_mesh(source, scale=(1.0, 1.0, 1.0)):
    """(vertices, triangles) from a mesh file (STL/OBJ/... via trimesh) or a
    (vertices, faces) pair."""
    if isinstance(source, (str, Path)):
        import trimesh

        path = Path(source)
        if not path.is_file():
            raise TaskError(f"{path}: mesh file not found")
        try:
            mesh = trimesh.load(str(path), force="mesh")
        except Exception as exc:  # trimesh raises many types for bad files
            raise TaskError(f"{path}: cannot read mesh: {exc}") from exc
        vertices, faces = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32)
    else:
        vertices, faces = source
        vertices = np.asarray(vertices, float)
        faces = np.asarray(faces, np.int32)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) < 4:
        raise ValueError(f"mesh: expected at least 4 vertices of shape (N, 3), got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        raise ValueError(f"mesh: expected triangles of shape (M, 3), got {faces.shape}")
    return vertices * np.asarray(scale, float), faces


def convex_hull(vertices, faces):
    import trimesh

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
