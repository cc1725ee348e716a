"""Replay regression: a recording's inputs through a node again, its outputs compared with the
recorded ones, the first divergence reported with its time and values.

    log = read_log("my-run.mcap")
    handler = ControllerHandler(make_controller("idwa", config))
    assert_replay(log, handler.handle, inputs=("odom", "scan", "plan", "goal_pose"), outputs=("cmd_vel",))
    assert_replay(log, handler.handle, ..., tolerance={"twist.linear.x": 1e-6, "twist.angular.z": 1e-6})

`handle(key, msg)` is a service handler's entry (ControllerHandler.handle, PlannerHandler.handle...):
one decoded message in, the [(key, message)] to publish out. The inputs are fed in log order
(the order the recorder received them) as the bus would have handed them (wolfnav.logs.reader's
checks). For a node running as a process, `replay_live` publishes the inputs on the bus instead
and collects what the node answers.

Pairing: `by="stamp"` pairs a replayed and a recorded output of a key by header stamp (the
recorded copy that came last, where a stamp was answered twice); `by="order"` by position.
Comparison: exact, field by field (floats bit for bit), unless `tolerance` gives an absolute
tolerance for every number (a float) or per field path (a dict; a path covers its sub-fields:
"twist" covers "twist.linear.x"). Header stamps are how outputs pair, so with by="stamp" they
match by construction.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, is_dataclass
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from wolfnav import topics
from wolfnav.schemas import messages as m


@dataclass
class Divergence:
    key: str
    t_s: float | None  # sim time (header stamp) of the message, when it has one
    index: int  # position among the outputs of `key` in the comparison order
    field: str  # dotted path ("twist.angular.z", "ranges[12]"), or "" for a missing/extra message
    recorded: Any
    replayed: Any

    def __str__(self) -> str:
        at = f"t = {self.t_s:.3f} s" if self.t_s is not None else f"#{self.index}"
        if self.recorded is _MISSING:
            return f"{self.key} at {at}: replayed but not in the recording: {_short(self.replayed)}"
        if self.replayed is _MISSING:
            return f"{self.key} at {at}: recorded but not replayed: {_short(self.recorded)}"
        return f"{self.key} at {at}: {self.field} recorded {self.recorded!r}, replayed {self.replayed!r}"


class _Missing:
    def __repr__(self) -> str:
        return "<missing>"


_MISSING = _Missing()


@dataclass
class ReplayResult:
    compared: dict[str, int]  # per output key, how many pairs were compared
    divergence: Divergence | None  # the first one in time, or None when all matched
    divergences: int  # how many compared messages differ (or are missing on one side)

    @property
    def ok(self) -> bool:
        return self.divergence is None


def recorded_inputs(log, inputs: Iterable[str]) -> list[tuple[Any, str, Any]]:
    """(log Message, key, decoded message) of the chosen keys, in log order."""
    wanted = set(inputs)
    return [(rec, rec.key, msg) for rec, msg in log.iter_decoded() if rec.key in wanted]


def replay_handler(log, handle: Callable[[str, Any], Iterable[tuple[str, Any]]], inputs: Iterable[str],
                   outputs: Iterable[str] | None = None) -> list[tuple[str, Any]]:
    """Feed the recording's `inputs` through handle(key, msg); what it put out on `outputs` (all keys
    when None), in order."""
    keep = None if outputs is None else set(outputs)
    out = []
    for _, key, msg in recorded_inputs(log, inputs):
        for k, o in handle(key, msg) or ():
            if keep is None or k in keep:
                out.append((k, o))
    return out


def replay_live(client, log, inputs: Sequence[str], outputs: Sequence[str], answer_to: str = "scan",
                timeout_s: float = 5.0) -> list[tuple[str, Any]]:
    """Publish the recording's `inputs` through `client` (a wolfnav.testing.BusClient connected to a
    running node) in log order; after each `answer_to` message, wait until every output key has
    an answer with that stamp (or timeout_s), so the node sees the inputs as in a lockstep run.
    What the node put out on `outputs`, in order of arrival."""
    client.subscribe(*outputs)
    for key in inputs:  # plain keys are not cached: a message before the node listens is lost
        if not topics.topic(key).latched:
            client.wait_matched(key, timeout_s)
    for _, key, msg in recorded_inputs(log, inputs):
        client.publish(key, msg)
        if key == answer_to and hasattr(msg, "header"):
            ns = m.to_ns(msg.header.stamp)
            try:
                client.wait_until(lambda: all(any(_stamp_ns(o) == ns for o in client.received(k)) for k in outputs),
                                  timeout_s)
            except TimeoutError:
                pass  # a missing answer shows up as a divergence
    return [(k, o) for k in outputs for o in client.received(k)]


def compare(recorded: Sequence[tuple[str, Any]], replayed: Sequence[tuple[str, Any]], *, by: str = "stamp",
            tolerance: float | dict[str, float] | None = None) -> ReplayResult:
    """Compare two [(key, message)] lists key by key; see the module docstring."""
    if by not in ("stamp", "order"):
        raise ValueError(f"by must be 'stamp' or 'order', not {by!r}")
    keys = sorted({k for k, _ in recorded} | {k for k, _ in replayed})
    compared, found, count = {}, [], 0
    for key in keys:
        a = [o for k, o in recorded if k == key]
        b = [o for k, o in replayed if k == key]
        if by == "stamp":
            ra, rb = {_stamp_ns(o): o for o in a}, {_stamp_ns(o): o for o in b}
            order = sorted(set(ra) | set(rb), key=lambda s: (s is None, s or 0))
            pairs = [(i, s, ra.get(s, _MISSING), rb.get(s, _MISSING)) for i, s in enumerate(order)]
        else:
            pairs = [(i, None, a[i] if i < len(a) else _MISSING, b[i] if i < len(b) else _MISSING)
                     for i in range(max(len(a), len(b)))]
        compared[key] = len(pairs)
        for i, stamp, x, y in pairs:
            if x is _MISSING or y is _MISSING:
                diff = ("", x, y)
            else:
                diff = first_difference(x, y, tolerance)
            if diff is not None:
                count += 1
                msg = y if x is _MISSING else x
                t = stamp * 1e-9 if stamp is not None else (_stamp_ns(msg) * 1e-9 if _stamp_ns(msg) is not None else None)
                found.append(Divergence(key, t, i, *diff))
    found.sort(key=lambda d: (d.t_s is None, d.t_s or 0.0, d.index))
    return ReplayResult(compared, found[0] if found else None, count)


def check_replay(log, handle, inputs: Iterable[str], outputs: Sequence[str], *, by: str = "stamp",
                 tolerance: float | dict[str, float] | None = None) -> ReplayResult:
    """replay_handler, then compare with the recording's own messages of `outputs`."""
    replayed = replay_handler(log, handle, inputs, outputs)
    recorded = [(rec.key, msg) for rec, msg in log.iter_decoded() if rec.key in set(outputs)]
    return compare(recorded, replayed, by=by, tolerance=tolerance)


def assert_replay(log, handle, inputs: Iterable[str], outputs: Sequence[str], *, by: str = "stamp",
                  tolerance: float | dict[str, float] | None = None) -> ReplayResult:
    """check_replay; AssertionError naming the first divergence (time, field, both values)."""
    result = check_replay(log, handle, inputs, outputs, by=by, tolerance=tolerance)
    if not result.ok:
        raise AssertionError(f"replay diverges from the recording in {result.divergences} of "
                             f"{sum(result.compared.values())} messages; first: {result.divergence}")
    if not any(result.compared.values()):
        raise AssertionError(f"nothing to compare: neither the recording nor the replay has {', '.join(outputs)}")
    return result


def first_difference(a: Any, b: Any, tolerance: float | dict[str, float] | None = None,
                     path: str = "") -> tuple[str, Any, Any] | None:
    """(field path, a's value, b's value) of the first field where two messages differ; None if none."""
    if is_dataclass(a) and is_dataclass(b) and not isinstance(a, type):
        if type(a).__name__ != type(b).__name__:
            return (path or "<type>", type(a).__name__, type(b).__name__)
        for f in fields(a):
            d = first_difference(getattr(a, f.name), getattr(b, f.name), tolerance, f"{path}.{f.name}" if path else f.name)
            if d is not None:
                return d
        return None
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray) or isinstance(a, (list, tuple)):
        a_list, b_list = list(a), list(b)
        if len(a_list) != len(b_list):
            return (f"{path} (length)", len(a_list), len(b_list))
        tol = _tolerance(tolerance, path)
        if isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.dtype.kind in "fiu" and b.dtype.kind in "fiu":
            x, y = a.astype(float), b.astype(float)
            with np.errstate(invalid="ignore"):  # inf - inf: equal infinities already matched
                bad = ~((x == y) | (np.isnan(x) & np.isnan(y)) | (np.abs(x - y) <= tol))
            if bad.any():
                i = int(np.argmax(bad))
                return (f"{path}[{i}]", a[i].item(), b[i].item())
            return None
        for i, (x, y) in enumerate(zip(a_list, b_list)):
            d = first_difference(x, y, tolerance, f"{path}[{i}]")
            if d is not None:
                return d
        return None
    if isinstance(a, (int, float, np.number)) and isinstance(b, (int, float, np.number)) \
            and not isinstance(a, bool) and not isinstance(b, bool):
        x, y = float(a), float(b)
        if x == y or (math.isnan(x) and math.isnan(y)) or abs(x - y) <= _tolerance(tolerance, path):
            return None
        return (path, a, b)
    return None if a == b else (path, a, b)


def _tolerance(tolerance, path: str) -> float:
    if tolerance is None:
        return 0.0
    if isinstance(tolerance, (int, float)):
        return float(tolerance)
    best, tol = -1, 0.0  # the longest field path that covers this one
    bare = path.split("[")[0]
    for name, t in tolerance.items():
        if (bare == name or bare.startswith(name + ".")) and len(name) > best:
            best, tol = len(name), float(t)
    return tol


def _stamp_ns(msg) -> int | None:
    header = getattr(msg, "header", None)
    return m.to_ns(header.stamp) if header is not None else None


def _short(msg: Any, limit: int = 160) -> str:
    text = repr(msg)
    return text if len(text) <= limit else text[:limit] + "..."
