"""Output paths of a command: checked before any work starts, and tracked
so that an interrupted command leaves no partial file behind (a file it
created or changed is removed), and so that `bench` can list what it wrote
in a manifest and clear its previous run's files before the next."""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..errors import TaskError

MANIFEST = "manifest.json"
MANIFEST_FORMAT = "tetherplan.manifest/1"


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _creatable(path: Path, option: str, what: str) -> None:
    """Refuse `path` unless its missing parent folders can be made and it can be written."""
    base = _nearest_existing(path.parent)   # an existing file there is overwritten, not refused
    if base.exists() and not base.is_dir():
        raise TaskError(f"{option} {path}: {base} is a file, not a folder: cannot write the {what} there")
    if not os.access(base, os.W_OK | os.X_OK):
        raise TaskError(f"{option} {path}: {base} is not writable: cannot write the {what} there")


def check_output_file(path, option: str, what: str = "output") -> Path:
    """A file the command will write: not a folder, and writable (or
    creatable, with its folders). Raises TaskError naming the option."""
    path = Path(path)
    if path.is_dir():
        raise TaskError(f"{option} {path}: is a folder, expected a file name for the {what}")
    if path.exists() and not os.access(path, os.W_OK):
        raise TaskError(f"{option} {path}: the file is not writable")
    if not path.name:
        raise TaskError(f"{option} {path}: expected a file name for the {what}")
    _creatable(path, option, what)
    return path


def check_output_folder(path, option: str, what: str = "outputs") -> Path:
    """A folder the command will write into: a folder (or creatable) and writable."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise TaskError(f"{option} {path}: is a file, expected a folder for the {what}")
    if path.exists():
        if not os.access(path, os.W_OK | os.X_OK):
            raise TaskError(f"{option} {path}: the folder is not writable")
    else:
        _creatable(path, option, what)
    return path


def _snapshot(paths) -> dict[Path, tuple[int, int]]:
    """(mtime_ns, size) of every file at or under `paths`."""
    seen = {}
    for p in paths:
        p = Path(p)
        if p.is_file():
            st = p.stat()
            seen[p.resolve()] = (st.st_mtime_ns, st.st_size)
        elif p.is_dir():
            for q in p.rglob("*"):
                if q.is_file():
                    st = q.stat()
                    seen[q.resolve()] = (st.st_mtime_ns, st.st_size)
    return seen


class Outputs:
    """The files and folders a command writes. `written()` lists the files
    created or changed since the command started; `discard()` removes them
    (and the folders that became empty)."""

    def __init__(self, paths=()):
        self.paths = [Path(p) for p in paths if p is not None]
        self.before = _snapshot(self.paths)

    def written(self) -> list[Path]:
        now = _snapshot(self.paths)
        return sorted(p for p, stamp in now.items() if self.before.get(p) != stamp)

    def discard(self) -> list[Path]:
        removed = []
        for p in self.written():
            try:
                p.unlink()
                removed.append(p)
            except OSError:
                pass
        for root in self.paths:
            if root.is_dir():
                for d in sorted((q for q in root.rglob("*") if q.is_dir()), key=lambda q: -len(q.parts)):
                    try:
                        d.rmdir()   # only when empty
                    except OSError:
                        pass
        return removed


def clear_previous(folder) -> list[Path]:
    """Remove the files a previous run listed in `folder`'s manifest (only
    those, and only inside the folder), and the manifest."""
    folder = Path(folder)
    manifest = folder / MANIFEST
    if not manifest.is_file():
        return []
    try:
        data = json.loads(manifest.read_text())
        files = data["files"] if data.get("format") == MANIFEST_FORMAT else []
    except (ValueError, KeyError, TypeError, AttributeError, OSError):
        files = []
    removed, root = [], folder.resolve()
    for name in files:
        p = (folder / str(name)).resolve()
        if root in p.parents and p.is_file():
            p.unlink()
            removed.append(p)
    manifest.unlink()
    for d in sorted((q for q in folder.rglob("*") if q.is_dir()), key=lambda q: -len(q.parts)):
        try:
            d.rmdir()
        except OSError:
            pass
    return removed


def write_manifest(folder, outputs: Outputs, command: str) -> Path:
    """`folder`/manifest.json: the files this run wrote, relative to the folder."""
    folder = Path(folder)
    root = folder.resolve()
    files = [str(p.relative_to(root)) for p in outputs.written() if root in p.parents and p.name != MANIFEST]
    path = folder / MANIFEST
    tmp = path.with_name(f".{MANIFEST}.tmp")
    tmp.write_text(json.dumps({"format": MANIFEST_FORMAT, "command": command, "files": files}, indent=1) + "\n")
    os.replace(tmp, path)
    return path
