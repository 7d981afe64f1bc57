"""Reading the project's JSON files, each versioned by its `format` key."""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import TaskError


def read_versioned_json(path, kind: str, format_name: str, hint: str = "") -> dict:
    """The mapping in the JSON file `path` whose `format` is `format_name`;
    TaskError naming the file (a `kind` file) and what is wrong otherwise."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise TaskError(f"{path}: {kind} file not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise TaskError(f"{path}: not a JSON {kind} file{hint}: {exc}") from exc
    if not isinstance(data, dict) or data.get("format") != format_name:
        got = data.get("format") if isinstance(data, dict) else data
        raise TaskError(f"{path}: format: expected {format_name!r}, got {got!r}")
    return data
