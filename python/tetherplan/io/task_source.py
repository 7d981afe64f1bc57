"""Reading task files for validation: YAML parsed with the line of every key
path, the JSON Schema check, and schema errors turned into messages that
name the file, the line, the key path and what was expected."""

from __future__ import annotations

import difflib
import json
import re
from functools import lru_cache
from pathlib import Path

import yaml

from ..errors import TaskError

SCHEMA_PATH = Path(__file__).resolve().parent / "schemas" / "task.schema.json"


# ---------------------------------------------------------------------------
# YAML with line numbers per key path


# libyaml's parser when PyYAML has it (ten times faster on large files; the
# same nodes, marks and errors), else PyYAML's own.
_BaseLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Loader(_BaseLoader):
    """SafeLoader that also reads ``1e-3`` (no dot) as a float, as YAML 1.2
    and JSON do; PyYAML's YAML 1.1 rules would make it a string."""


_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _path_str(parts) -> str:
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += f".{p}" if out else str(p)
    return out


class Source:
    """One YAML file: its display name, directory, data and the line of every
    key path (``goals[0].position`` -> 12)."""

    def __init__(self, display: str, directory: Path, text: str):
        self.display = display
        self.directory = directory
        self.lines: dict[str, int] = {}
        try:
            loader = _Loader(text)
            try:
                node = loader.get_single_node()
                if node is not None:
                    self._walk(node, ())
                self.data = loader.construct_document(node) if node is not None else None
            finally:
                loader.dispose()
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            where = f"{display}:{mark.line + 1}" if mark else display
            problem = ": ".join(str(x) for x in (exc.context, exc.problem) if x)
            raise TaskError(f"{where}: not valid YAML: {problem}") from None
        except yaml.YAMLError as exc:
            raise TaskError(f"{display}: not valid YAML: {exc}") from None

    def _walk(self, node, parts):
        self.lines.setdefault(_path_str(parts), node.start_mark.line + 1)
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key_node, value_node in node.value:
                key = key_node.value if isinstance(key_node, yaml.ScalarNode) else None
                if key is None or key == "<<":
                    continue
                if key in seen:
                    self.fail(parts + (key,), f"duplicate key (first given on line {seen[key]})",
                              line=key_node.start_mark.line + 1)
                seen[key] = key_node.start_mark.line + 1
                self.lines[_path_str(parts + (key,))] = key_node.start_mark.line + 1
                self._walk(value_node, parts + (key,))
        elif isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                self._walk(item, parts + (i,))

    def line(self, parts) -> int | None:
        parts = tuple(parts)
        while parts:
            key = _path_str(parts)
            if key in self.lines:
                return self.lines[key]
            parts = parts[:-1]
        return None

    def where(self, parts, line=None) -> str:
        line = line if line is not None else (self.line(parts) if parts else None)
        return f"{self.display}:{line}" if line else self.display

    def fail(self, parts, message, line=None):
        parts = tuple(parts)
        key = _path_str(parts)
        raise TaskError(f"{self.where(parts, line)}: {key + ': ' if key else ''}{message}")


class DictSource(Source):
    """A task given as a Python dict (no file, no lines)."""

    def __init__(self, display: str, directory: Path, data):
        self.display = display
        self.directory = directory
        self.lines = {}
        self.data = data


# ---------------------------------------------------------------------------
# JSON Schema validation with readable messages


@lru_cache(maxsize=None)
def schema() -> dict:
    """The task file JSON Schema (draft 2020-12)."""
    return json.loads(SCHEMA_PATH.read_text())


@lru_cache(maxsize=None)
def _validator(ref: str | None):
    import jsonschema

    s = schema()
    if ref:
        s = {"$schema": s["$schema"], "$defs": s["$defs"], "$ref": ref}
    return jsonschema.Draft202012Validator(s)


def short_repr(value, limit=70) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _type_name(value) -> str:
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, dict):
        return "object"
    if isinstance(value, list):
        return "array"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "number"
    if isinstance(value, str):
        return "string"
    return "null"


def _branch_matches(branch: dict, value) -> bool:
    t = branch.get("type")
    if t is None:
        return False
    types = t if isinstance(t, list) else [t]
    vt = _type_name(value)
    return vt in types or (vt == "integer" and "number" in types)


def _orientation_problem(inst: dict) -> str:
    if "ref" in inst and any(k in inst for k in ("position", "quaternion", "rotation")):
        return "a goal is either a reference (ref) or a pose (position, quaternion | rotation), not both"
    if "position" not in inst and "ref" not in inst:
        return "missing position (or ref, to use a catalogue goal)"
    if "quaternion" in inst and "rotation" in inst:
        return "give the orientation as quaternion or as rotation, not both"
    if "quaternion" not in inst and "rotation" not in inst:
        return "missing orientation: give quaternion [x, y, z, w] or rotation (3x3)"
    return ""


def _schema_messages(error, src: Source):
    """[(line, message)] for one jsonschema error."""
    parts = tuple(error.absolute_path)
    inst = error.instance
    v = error.validator
    sch = error.schema if isinstance(error.schema, dict) else {}
    if v == "required":
        missing = [k for k in error.validator_value if not (isinstance(inst, dict) and k in inst)]
        return [(src.line(parts), f"{src.where(parts)}: {_path_str(parts + (k,))}: missing required key")
                for k in missing]
    if v == "additionalProperties":
        known = sorted(sch.get("properties", {}))
        out = []
        for k in inst:
            if k in known:
                continue
            close = difflib.get_close_matches(str(k), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            p = parts + (k,)
            out.append((src.line(p), f"{src.where(p)}: {_path_str(p)}: unknown key{hint}; "
                                     f"known keys: {', '.join(known)}"))
        return out
    if v in ("oneOf", "anyOf"):
        branches = error.validator_value
        for i, b in enumerate(branches):
            if isinstance(b, dict) and b.get("type") == "object" and isinstance(inst, dict):
                sub = [e for e in error.context if e.relative_schema_path and e.relative_schema_path[0] == i]
                if sub:
                    return [m for e in sub for m in _schema_messages(e, src)][:1]
        if isinstance(inst, dict) and v == "oneOf" and all(isinstance(b, dict) and "type" not in b for b in branches):
            problem = _orientation_problem(inst)
            if problem:
                return [(src.line(parts), f"{src.where(parts)}: {_path_str(parts)}: {problem}")]
        # A typed branch that matches the value's type: report what is wrong inside it.
        for i, b in enumerate(branches):
            if isinstance(b, dict) and _branch_matches(b, inst) and "x-expected" not in sch:
                sub = [e for e in error.context if e.relative_schema_path and e.relative_schema_path[0] == i]
                if sub:
                    return [m for e in sub for m in _schema_messages(e, src)][:1]
    if v == "not" and isinstance(inst, dict):
        keys = []

        def collect(s):
            if isinstance(s, dict):
                keys.extend(k for k in s.get("required", []) if k in inst)
                for sub in s.get("anyOf", []):
                    collect(sub)
        collect(error.validator_value)
        if keys:
            k = keys[0]
            p = parts + (k,)
            if parts and parts[0] == "obstacles":
                reason = f"does not apply to a {inst.get('type', 'box')} obstacle"
            elif parts and parts[0] == "goals" and "ref" in inst:
                reason = "not allowed together with ref (a goal is a reference or a pose)"
            else:
                reason = "not allowed here"
            return [(src.line(p), f"{src.where(p)}: {_path_str(p)}: {reason}")]
    expected = sch.get("x-expected")
    key = _path_str(parts)
    prefix = f"{src.where(parts)}: {key + ': ' if key else ''}"
    if expected:
        return [(src.line(parts), f"{prefix}expected {expected}, got {short_repr(inst)}")]
    return [(src.line(parts), f"{prefix}{error.message}")]


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _plainly_valid_obstacle(o) -> bool:
    """True only for an obstacle the schema certainly accepts (the common
    shapes, checked directly: schema validation of thousands of obstacles
    takes seconds); anything else goes through the schema for its message."""
    if not isinstance(o, dict):
        return False
    kind = o.get("type", "box")
    keys = {"box": {"name", "type", "center", "size", "yaw"}, "cylinder": {"name", "type", "center", "radius", "length", "yaw"},
            "sphere": {"name", "type", "center", "radius"}}.get(kind) if isinstance(kind, str) else None
    if keys is None or not set(o) <= keys or "center" not in o:
        return False
    if "name" in o and not (isinstance(o["name"], str) and o["name"]):
        return False
    c = o["center"]
    if not (isinstance(c, list) and len(c) == 3 and all(_number(v) for v in c)):
        return False
    if "yaw" in o and not _number(o["yaw"]):
        return False
    if kind == "box":
        s = o.get("size")
        return isinstance(s, list) and len(s) == 3 and all(_number(v) and v > 0 for v in s)
    need = ("radius", "length") if kind == "cylinder" else ("radius",)
    return all(k in o and _number(o[k]) and o[k] > 0 for k in need)


def validate_schema(data, src: Source, ref: str | None = None) -> None:
    obstacles = data.get("obstacles") if ref is None and isinstance(data, dict) else None
    if isinstance(obstacles, list) and len(obstacles) > 100:
        # The obstacles one by one, those of the common shapes directly.
        errors = list(_validator(ref).iter_errors({k: v for k, v in data.items() if k != "obstacles"}))
        item = _validator("#/$defs/obstacle")
        for i, o in enumerate(obstacles):
            if not _plainly_valid_obstacle(o):
                for e in item.iter_errors(o):
                    e.path.extendleft([i, "obstacles"])
                    errors.append(e)
        errors.sort(key=lambda e: [str(p) for p in e.absolute_path])
    else:
        errors = sorted(_validator(ref).iter_errors(data), key=lambda e: [str(p) for p in e.absolute_path])
    messages = []
    for e in errors:
        for m in _schema_messages(e, src):
            if m not in messages:
                messages.append(m)
    if messages:
        messages.sort(key=lambda m: m[0] or 0)
        text = messages[0][1]
        if len(messages) > 1:
            extra = [m[1] for m in messages[1:10]]
            more = f"\n  ... and {len(messages) - 10} more" if len(messages) > 10 else ""
            text += "\n  " + "\n  ".join(extra) + more
        raise TaskError(text)
