"""The one codec for every message on the bus: ROS 2 types in CDR, without ROS.

Built on rosbags' ROS 2 Jazzy type store (the standard types) plus our own .msg files under
schemas/msg/<package>/msg/, registered at import. The store starts with the types the project uses
(CORE_TYPES, from a cache of their definitions: importing the whole store cost every process
0.1-0.4 s); any other Jazzy type is added on first use. Payloads are CDR little-endian with the 4-byte
encapsulation header 00 01 00 00, the bytes zenoh-bridge-ros2dds carries (docs/interfaces.md §3).
Primitive arrays come and go as numpy arrays.

`decode` is strict: a payload that is truncated, too long, of another type, or carries NaN/inf in
a field that must be finite raises DecodeError, so a service can drop it and count it.
"""
from __future__ import annotations

import math
import os
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable

import numpy as np
from rosbags.typesys import get_types_from_msg
from rosbags.typesys.store import Typestore

ROS_DISTRO = "jazzy"
MSG_DIR = Path(__file__).parent / "msg"

# Fields allowed to be non-finite, by type: REP 117 gives +inf/-inf/NaN meaning in scan ranges.
NONFINITE_OK: dict[str, frozenset[str]] = {
    "sensor_msgs/msg/LaserScan": frozenset({"ranges", "intensities"}),
}

_FLOAT_TYPES = {"float32", "float64"}


class DecodeError(ValueError):
    """A payload that is not a valid message of the expected type."""


# The types this project makes and reads (topics, messages.py, rosout, tf); the store starts with
# these and their fields' types. Any other type of the Jazzy store (a bag from a real robot) is
# added the first time it is asked for.
CORE_TYPES = (
    "rosgraph_msgs/msg/Clock", "nav_msgs/msg/Odometry", "sensor_msgs/msg/LaserScan",
    "geometry_msgs/msg/TwistStamped", "geometry_msgs/msg/Twist", "nav_msgs/msg/OccupancyGrid",
    "geometry_msgs/msg/PoseStamped", "nav_msgs/msg/Path", "visualization_msgs/msg/MarkerArray",
    "visualization_msgs/msg/MeshFile", "sensor_msgs/msg/CompressedImage", "rcl_interfaces/msg/Log",
    "tf2_msgs/msg/TFMessage", "std_msgs/msg/ColorRGBA",
)
_CACHE_FORMAT = 1


def _custom_types() -> dict:
    types: dict = {}
    for path in sorted(MSG_DIR.glob("*/msg/*.msg")):
        typename = f"{path.parent.parent.name}/msg/{path.stem}"
        types.update(get_types_from_msg(path.read_text(), typename))
    return types


def _full_typestore() -> Typestore:
    """rosbags' whole Jazzy store plus our types: importing it builds every type of six ROS
    distributions (0.1-0.4 s, paid by each of a run's processes before this cache)."""
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    ts.register(_custom_types())
    return ts


def _closure(fielddefs: dict, roots) -> dict:
    """The field definitions of `roots` and of every type their fields name, recursively."""
    out: dict = {}
    todo = list(roots)
    while todo:
        name = todo.pop()
        if name in out or name not in fielddefs:
            continue
        out[name] = fielddefs[name]
        stack = [fielddefs[name]]
        while stack:  # a field description nests tuples; a type it names is a string key of the store
            item = stack.pop()
            if isinstance(item, str):
                if item in fielddefs and item not in out:
                    todo.append(item)
            elif isinstance(item, (tuple, list)):
                stack.extend(item)
    return out


def _cache_path() -> Path:
    import hashlib

    import rosbags.typesys

    store = os.stat(Path(rosbags.typesys.__file__).parent / "stores" / f"ros2_{ROS_DISTRO}.py")  # another rosbags: another key
    key = hashlib.sha256(repr((_CACHE_FORMAT, ROS_DISTRO, CORE_TYPES, store.st_size, store.st_mtime_ns,
                               [(p.name, p.read_bytes()) for p in sorted(MSG_DIR.glob("*/msg/*.msg"))])).encode())
    return Path(__file__).parent / "__pycache__" / f"typestore-{key.hexdigest()[:16]}.pickle"


def _core_fielddefs() -> dict:
    """The field definitions of CORE_TYPES (with our types), from a pickle beside this file's
    bytecode, written by the first process that builds the full store; a folder it cannot write
    only means every process builds it again."""
    import pickle

    path = _cache_path()
    try:
        return pickle.loads(path.read_bytes())
    except (OSError, pickle.PickleError, EOFError, AttributeError, ImportError):
        pass
    full = _full_typestore()
    defs = _closure(full.fielddefs, CORE_TYPES + tuple(_custom_types()))
    try:
        path.parent.mkdir(exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(pickle.dumps(defs))
        tmp.replace(path)  # whole or not at all, whichever process of a run writes it first
    except OSError:
        pass
    return defs


class _OnDemand(dict):
    """`Typestore.types` / `.fielddefs` that fetch a type missing from the core set (and the types
    it names) from the full store on first use, so every Jazzy type still works."""

    def __missing__(self, typename):
        if not _add_from_full(typename):
            raise KeyError(typename)
        return dict.__getitem__(self, typename)

    def __contains__(self, typename) -> bool:
        return dict.__contains__(self, typename) or _add_from_full(typename)


_FULL: list[Typestore] = []  # the full store, built once when a type outside the core set is asked for


def _add_from_full(typename) -> bool:
    if not isinstance(typename, str) or "/" not in typename:
        return False
    if not _FULL:
        _FULL.append(_full_typestore())
    full = _FULL[0]
    if typename not in full.fielddefs:
        return False
    missing = {k: v for k, v in _closure(full.fielddefs, [typename]).items() if not dict.__contains__(TYPESTORE.fielddefs, k)}
    TYPESTORE.register(missing)
    return True


def _build_typestore() -> Typestore:
    ts = Typestore()
    ts.types, ts.fielddefs = _OnDemand(), _OnDemand()
    ts.register(_core_fielddefs())  # one module of classes for every core type
    return ts


TYPESTORE: Typestore = _build_typestore()
CUSTOM_TYPES: tuple[str, ...] = tuple(
    f"{p.parent.parent.name}/msg/{p.stem}" for p in sorted(MSG_DIR.glob("*/msg/*.msg"))
)


def msg_class(typename: str) -> type:
    """The message dataclass of a type, e.g. msg_class('geometry_msgs/msg/TwistStamped')."""
    try:
        return TYPESTORE.types[typename]
    except KeyError:
        raise KeyError(f"unknown message type {typename!r}") from None


class Preencoded:
    """A message whose CDR bytes were written directly (sim/obstacles of a large world): `encode`
    passes the bytes on as they are; reading a field decodes them once, for in-process readers."""

    def __init__(self, typename: str, payload: bytes):
        self.typename, self.payload = typename, payload
        self._msg = None

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        if self._msg is None:
            self._msg = decode(self.typename, self.payload, check_finite=False)
        return getattr(self._msg, name)


def encode(typename: str, msg: Any) -> bytes:
    """Message -> CDR little-endian bytes with the encapsulation header."""
    if isinstance(msg, Preencoded) and msg.typename == typename:
        return msg.payload
    return bytes(TYPESTORE.serialize_cdr(msg, typename, little_endian=True))


def decode(typename: str, data: bytes | memoryview, *, check_finite: bool = True) -> Any:
    """CDR bytes -> message; raises DecodeError with the reason (and field path for NaN/inf)."""
    try:
        msg = TYPESTORE.deserialize_cdr(data, typename)
    except Exception as exc:  # rosbags raises several kinds on garbage; all mean "not this type"
        raise DecodeError(f"not a valid {typename}: {exc}") from None
    if check_finite:
        bad = _finite_checker(typename)(msg, "")
        if bad:
            raise DecodeError(f"non-finite value in {typename} field {bad}")
    return msg


@lru_cache(maxsize=None)
def definition(typename: str) -> str:
    """The full rosbag2-style definition text (ROS 2 style) for MCAP ros2msg schemas."""
    text, _ = TYPESTORE.generate_msgdef(typename, ros_version=2)
    return text


def first_nonfinite(typename: str, msg: Any) -> str:
    """Path of the first field holding NaN/inf where a finite value is required, or ''."""
    return _finite_checker(typename)(msg, "")


Checker = Callable[[Any, str], str]


@lru_cache(maxsize=None)
def _finite_checker(typename: str) -> Checker:
    """Compile, once per type, a walk over the float fields that must be finite."""
    _, fields = TYPESTORE.fielddefs[typename]
    skip = NONFINITE_OK.get(typename, frozenset())
    steps: list[Checker] = []
    for name, (nodetype, spec) in fields:
        if name in skip:
            continue
        step = _field_checker(name, int(nodetype), spec)
        if step is not None:
            steps.append(step)

    def check(msg: Any, prefix: str) -> str:
        for step in steps:
            bad = step(msg, prefix)
            if bad:
                return bad
        return ""

    return check


def _field_checker(name: str, nodetype: int, spec) -> Checker | None:
    BASE, NAME, ARRAY, SEQUENCE = 1, 2, 3, 4
    if nodetype == BASE:
        if spec[0] not in _FLOAT_TYPES:
            return None
        return lambda m, p: "" if math.isfinite(getattr(m, name)) else p + name
    if nodetype == NAME:
        return lambda m, p: _finite_checker(spec)(getattr(m, name), p + name + ".")
    if nodetype in (ARRAY, SEQUENCE):
        (elem_type, elem_spec), _ = spec
        elem_type = int(elem_type)
        if elem_type == BASE:
            if elem_spec[0] not in _FLOAT_TYPES:
                return None
            return lambda m, p: "" if np.isfinite(getattr(m, name)).all() else p + name

        if elem_type == NAME:
            def check_seq(m, p):
                sub = _finite_checker(elem_spec)
                for i, item in enumerate(getattr(m, name)):
                    bad = sub(item, f"{p}{name}[{i}].")
                    if bad:
                        return bad
                return ""
            return check_seq
    return None
