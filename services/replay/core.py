"""The replay schedule: which message goes out at which offset from the start, no zenoh.

    items = schedule(log.messages, rate=1.0, topics=["scan", "odom"], exclude=[])
    for it in items: wait until start + it.offset_s, publish it.data on it.key

Offsets follow log_time (the recorder's receive time), divided by `rate`; `rate=0` makes every
offset 0 (as fast as possible, order kept). A key is latched when services/topics.py says so
(map, goal_pose, plan, planner/status): its publisher keeps the last sample for late joiners.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

from wolfnav import topics
from wolfnav.errors import InputError
from wolfnav.logs.reader import Message


@dataclass(frozen=True)
class Item:
    offset_s: float  # from the replay's start (or the loop's), already divided by the rate
    key: str
    data: bytes
    latched: bool


def schedule(messages: Sequence[Message], rate: float = 1.0, topics_: Iterable[str] = (),
             exclude: Iterable[str] = ()) -> list[Item]:
    """The messages to publish, in log_time order, with their offsets (see the module docstring)."""
    if not rate >= 0:
        raise InputError(f"must be >= 0, got {rate}", field="--rate")
    keep, drop = set(topics_), set(exclude)
    chosen = [msg for msg in messages if (not keep or msg.key in keep) and msg.key not in drop]
    if not chosen:
        return []
    _check_types(chosen)
    t0 = chosen[0].log_time_ns
    out = []
    for msg in chosen:
        offset = 0.0 if rate == 0 else (msg.log_time_ns - t0) * 1e-9 / rate
        t = topics.TOPICS.get(msg.key)
        out.append(Item(offset, msg.key, msg.data, bool(t and t.latched)))
    return out


def _check_types(chosen: Sequence[Message]) -> None:
    """A key recorded with another type than the bus carries (a robot's plain Twist cmd_vel, say)
    would reach our services as garbage: refuse it by name rather than publish it."""
    for msg in chosen:
        t = topics.TOPICS.get(msg.key)
        if t is not None and msg.type and msg.type != t.type:
            raise InputError(f"{msg.key} is {msg.type} in the recording but the bus carries {t.type}; "
                             f"leave it out with --exclude {msg.key}", field="--topic")


def duration_s(items: Sequence[Item]) -> float:
    return items[-1].offset_s if items else 0.0
