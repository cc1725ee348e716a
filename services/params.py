"""Parameters files (docs/interfaces.md §8): YAML in Nav2's layout, one file per launch.

    controller:
      ros__parameters:
        heading_weight: 1.0        # α, Head of (25)
        tracking:
          join_m: 0.15             # [m] ...

Each section is a frozen config dataclass of its service; this module knows nothing of which:
it maps dataclass fields to YAML and back, generically, so that dump and load walk the same
fields. `dump_yaml` writes the values with their unit and source as comments; `overlay` lays a
section's mapping over a base instance (only the keys given change: the rest keep what the
scenario or the code default gave). Every problem is an InputError naming the file and the field
path (`controller.ros__parameters.tracking.join_m`): a wrong type, a value out of the range the
field declares, an unknown key (a typo must never silently do nothing), or whatever the
dataclass's own `__post_init__` refuses.

A field may declare, in its metadata (`param(default, doc, ...)`): `doc` (where the value comes
from: the paper's formula or table, or ours), `unit` (else read off the name's suffix, `_m` is
metres), `min`/`max` (inclusive range) and `choices`.
"""
from __future__ import annotations

import dataclasses
import math
import os
import types
import typing
from pathlib import Path
from typing import Any

from wolfnav.errors import InputError

ROS_PARAMETERS = "ros__parameters"
ENV = "WOLFNAV_PARAMS"  # the file every service reads when --params is not given (`wolfnav run` sets it)
# The sections a file may hold, in the order `wolfnav params dump` writes them.
SECTIONS = ("robot", "controller", "planner", "sim", "mapserver", "recorder")

# name suffix -> unit, longest first (`_mps2` before `_mps`)
_UNITS = (("_mps2", "m/s²"), ("_rps2", "rad/s²"), ("_mps", "m/s"), ("_rps", "rad/s"), ("_rad", "rad"),
          ("_hz", "Hz"), ("_m", "m"), ("_s", "s"))


def param(default, doc: str = "", *, unit: str | None = None, min: float | None = None,
          max: float | None = None, choices: tuple | None = None):
    """A dataclass field with what the dump prints and the loader checks (see the module docstring)."""
    meta = {"doc": doc, "unit": unit, "min": min, "max": max, "choices": choices}
    if dataclasses.is_dataclass(default):
        return dataclasses.field(default_factory=lambda: default, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def unit_of(f: dataclasses.Field) -> str:
    if f.metadata.get("unit"):
        return f.metadata["unit"]
    return next((u for suffix, u in _UNITS if f.name.endswith(suffix)), "")


def _hints(cls) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _fields(cls_or_obj, skip: frozenset[str], prefix: str = ""):
    """(field, its type, its dotted name inside the section) of the fields not skipped."""
    hints = _hints(cls_or_obj if isinstance(cls_or_obj, type) else type(cls_or_obj))
    for f in dataclasses.fields(cls_or_obj):
        name = prefix + f.name
        if name not in skip:
            yield f, hints[f.name], name


# --- load --------------------------------------------------------------------------------------

def read_file(path: str | os.PathLike) -> dict[str, dict]:
    """The file's sections, each the mapping under `ros__parameters`; InputError on anything else."""
    from ruamel.yaml import YAML, YAMLError

    src = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", source=src, field="--params") from None
    try:
        doc = YAML(typ="safe", pure=True).load(text)
    except YAMLError as exc:
        raise InputError(f"not YAML: {' '.join(str(exc).split())}", source=src) from None
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise InputError("must be a mapping of service names to `ros__parameters`", source=src)
    out = {}
    for name, body in doc.items():
        if name not in SECTIONS:
            raise InputError(f"unknown section (known: {', '.join(SECTIONS)})", source=src, field=str(name))
        if not isinstance(body, dict) or set(body) != {ROS_PARAMETERS}:
            raise InputError(f"must hold exactly one key, {ROS_PARAMETERS}", source=src, field=str(name))
        values = body[ROS_PARAMETERS]
        if values is None:
            values = {}
        if not isinstance(values, dict):
            raise InputError(f"must be a mapping, got {_shown(values)}", source=src,
                             field=f"{name}.{ROS_PARAMETERS}")
        out[name] = values
    return out


def overlay(base, values: dict, section: str, source: str = "", skip: tuple[str, ...] = ()):
    """`base` (a dataclass instance) with the values of `values` laid over it, checked."""
    return _overlay(base, values, f"{section}.{ROS_PARAMETERS}", source, frozenset(skip), "")


def load_section(path: str | os.PathLike | None, section: str, base, skip: tuple[str, ...] = ()):
    """`base` with the file's `section` laid over it (base itself without a file or that section)."""
    if not path:
        return base
    values = read_file(path).get(section)
    return base if values is None else overlay(base, values, section, str(path), skip)


def add_params_argument(p) -> None:
    """`--params FILE` of a service (and of `wolfnav run`, which hands its file on to every service)."""
    p.add_argument("--params", metavar="FILE",
                   help=f"a parameters file (YAML, Nav2's layout; `wolfnav params dump` writes one); default ${ENV}")


def params_path(args) -> str | None:
    """The parameters file of a service: --params, else $WOLFNAV_PARAMS, else none."""
    return getattr(args, "params", None) or os.environ.get(ENV) or None


def _overlay(base, values: dict, at: str, source: str, skip: frozenset[str], prefix: str):
    known = {name.rsplit(".", 1)[-1]: (f, hint, name) for f, hint, name in _fields(base, skip, prefix)}
    for key in values:
        if key not in known:
            raise InputError(f"unknown key (known here: {', '.join(known) or 'none'})", source=source,
                             field=f"{at}.{key}")
    changes = {}
    for key, value in values.items():
        f, hint, name = known[key]
        path = f"{at}.{key}"
        current = getattr(base, f.name)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                raise InputError(f"expected a mapping, got {_shown(value)}", source=source, field=path)
            changes[f.name] = _overlay(current, value, path, source, skip, name + ".")
        else:
            changes[f.name] = _value(value, hint, f, path, source)
    try:
        return dataclasses.replace(base, **changes)
    except InputError as exc:  # the dataclass's own checks name the field inside it
        inner = exc.field
        last = at.rsplit(".", 1)[-1] + "."
        if inner.startswith(last):
            inner = inner[len(last):]
        raise InputError(exc.reason, source=source, field=f"{at}.{inner}" if inner else at) from None


def _value(value, hint, f: dataclasses.Field, path: str, source: str):
    def fail(reason: str):
        raise InputError(reason, source=source, field=path)

    args = typing.get_args(hint)
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        hint = next(a for a in args if a is not type(None))
        args = typing.get_args(hint)
    if hint is bool:
        if not isinstance(value, bool):
            fail(f"expected true or false, got {_shown(value)}")
        return value
    if hint is str:
        if not isinstance(value, str):
            fail(f"expected a string, got {_shown(value)}")
        out = value
    elif hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            fail(f"expected an integer, got {_shown(value)}")
        out = value
    elif hint is float:
        out = _number(value, fail)
    elif typing.get_origin(hint) is tuple:
        n = len(args)
        if not isinstance(value, list) or len(value) != n:
            fail(f"expected a list of {n} numbers, got {_shown(value)}")
        return tuple(_number(v, fail) for v in value)
    else:  # a type this loader does not know: a programming error, not the user's
        raise TypeError(f"{path}: unsupported parameter type {hint!r}")
    meta = f.metadata
    if meta.get("choices") and out not in meta["choices"]:
        fail(f"must be one of {', '.join(map(str, meta['choices']))}, got {_shown(out)}")
    if meta.get("min") is not None and out < meta["min"]:
        fail(f"must be at least {meta['min']:g}, got {out:g}")
    if meta.get("max") is not None and out > meta["max"]:
        fail(f"must be at most {meta['max']:g}, got {out:g}")
    return out


def _number(value, fail) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        fail(f"expected a number, got {_shown(value)}")
    if not math.isfinite(value):
        fail(f"expected a finite number, got {value}")
    return float(value)


def _shown(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    return repr(value)


# --- dump --------------------------------------------------------------------------------------

def to_dict(obj, skip: tuple[str, ...] = ()) -> dict:
    """The section's values as plain data (nested dicts, lists for tuples)."""
    return _to_dict(obj, frozenset(skip), "")


def _to_dict(obj, skip: frozenset[str], prefix: str) -> dict:
    out = {}
    for f, _, name in _fields(obj, skip, prefix):
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v):
            out[f.name] = _to_dict(v, skip, name + ".")
        else:
            out[f.name] = list(v) if isinstance(v, tuple) else v
    return out


def dump_yaml(sections: dict[str, tuple[object, tuple[str, ...]]], header: str = "") -> str:
    """YAML text of {section: (instance, skipped fields)}, each value with a comment of its unit
    and source. Deterministic: dump(load(dump())) is the same text."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    for section, (obj, skip) in sections.items():
        lines += [f"{section}:", f"  {ROS_PARAMETERS}:"]
        lines += _dump_fields(obj, frozenset(skip), "", 4)
    return "\n".join(lines) + "\n"


def _dump_fields(obj, skip: frozenset[str], prefix: str, indent: int) -> list[str]:
    pad = " " * indent
    lines = []
    for f, _, name in _fields(obj, skip, prefix):
        v = getattr(obj, f.name)
        note = _comment(f)
        if dataclasses.is_dataclass(v):
            lines.append(f"{pad}{f.name}:" + (f"  # {note}" if note else ""))
            lines += _dump_fields(v, skip, name + ".", indent + 2)
        else:
            lines.append(f"{pad}{f.name}: {_scalar(v)}" + (f"  # {note}" if note else ""))
    return lines


def _comment(f: dataclasses.Field) -> str:
    unit, doc = unit_of(f), f.metadata.get("doc", "")
    meta = f.metadata
    bounds = ""
    if meta.get("choices"):
        bounds = " | ".join(map(str, meta["choices"]))
    elif meta.get("min") is not None or meta.get("max") is not None:
        lo = "" if meta.get("min") is None else f"{meta['min']:g}"
        hi = "" if meta.get("max") is None else f"{meta['max']:g}"
        bounds = f"{lo}..{hi}"
    parts = [f"[{unit}]" if unit else "", f"({bounds})" if bounds else "", doc]
    return " ".join(p for p in parts if p)


def _scalar(v) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        text = repr(v)
        # YAML 1.1 readers (PyYAML, ROS 2's rcl parser) need a dot in an exponent float
        if "e" in text and "." not in text:
            mantissa, exp = text.split("e")
            text = f"{mantissa}.0e{exp}"
        return text
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_scalar(x) for x in v) + "]"
    raise TypeError(f"unsupported parameter value {v!r}")
