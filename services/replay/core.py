"""The replay schedule: which message goes out at which offset from the start, no zenoh.

    items = schedule(log.messages, rate=1.0, topics=["scan", "odom"], exclude=[])
    for it in items: wait until start + it.offset_s, publish it.data on it.key

Offsets follow log_time (the recorder's receive time), divided by `rate`; `rate=0` makes every
offset 0 (as fast as possible, order kept). A key is latched when services/topics.py says so
(map, goal_pose, plan, planner/status, tf_static): its publisher keeps the last sample for late
joiners.

cmd_vel goes out as the type the bus carries (`cmd_vel_type`, the replay's --cmd-vel-type),
whichever type it was recorded as: a TwistStamped loses its header, a Twist gets one stamped with
the sim time last seen before it (clock or odom, as `wolfnav report` reads it). Converted rather
than published as recorded, because the listeners of the replay (viz, a sim, a robot's bridge)
take the bus's type and would drop every command of the other one; converted rather than
refused, because a robot's Twist bag is a normal thing to replay into our viewer.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

from wolfnav import topics
from wolfnav.errors import InputError
from wolfnav.logs.reader import Message
from wolfnav.schemas import codec
from wolfnav.schemas import messages as m


@dataclass(frozen=True)
class Item:
    offset_s: float  # from the replay's start (or the loop's), already divided by the rate
    key: str
    data: bytes
    latched: bool


def schedule(messages: Sequence[Message], rate: float = 1.0, topics_: Iterable[str] = (),
             exclude: Iterable[str] = (), cmd_vel_type: str = "twist_stamped") -> list[Item]:
    """The messages to publish, in log_time order, with their offsets (see the module docstring)."""
    if not rate >= 0:
        raise InputError(f"must be >= 0, got {rate}", field="--rate")
    keep, drop = set(topics_), set(exclude)
    chosen = [msg for msg in messages if (not keep or msg.key in keep) and msg.key not in drop]
    if not chosen:
        return []
    _check_types(chosen)
    payloads = _cmd_vel_as(messages, topics.type_of("cmd_vel", cmd_vel_type))
    t0 = chosen[0].log_time_ns
    out = []
    for msg in chosen:
        offset = 0.0 if rate == 0 else (msg.log_time_ns - t0) * 1e-9 / rate
        t = topics.TOPICS.get(msg.key)
        out.append(Item(offset, msg.key, payloads.get(id(msg), msg.data), bool(t and t.latched)))
    return out


def _check_types(chosen: Sequence[Message]) -> None:
    """A key recorded with a type the bus never carries on it would reach our services as
    garbage: refuse it by name rather than publish it (cmd_vel's two types are converted)."""
    for msg in chosen:
        t = topics.TOPICS.get(msg.key)
        if t is not None and msg.type and msg.type not in t.types:
            raise InputError(f"{msg.key} is {msg.type} in the recording but the bus carries {t.type}; "
                             f"leave it out with --exclude {msg.key}", field="--topic")


def _cmd_vel_as(messages: Sequence[Message], want: str) -> dict[int, bytes]:
    """The new payload of every cmd_vel recorded as the other type, by id() of its Message."""
    out: dict[int, bytes] = {}
    sim_ns = 0
    for msg in messages:
        if msg.key in ("clock", "odom") and msg.stamp_ns is not None:
            sim_ns = msg.stamp_ns
        if msg.key != "cmd_vel" or msg.type == want or msg.type not in topics.TOPICS["cmd_vel"].types:
            continue
        try:
            cmd = codec.decode(msg.type, msg.data, check_finite=False)
        except codec.DecodeError:
            continue  # garbage as recorded stays garbage: the listeners drop it and count it
        out[id(msg)] = codec.encode(want, m.twist_of(cmd) if want == topics.TWIST else m.stamped_twist(cmd, sim_ns))
    return out


def duration_s(items: Sequence[Item]) -> float:
    return items[-1].offset_s if items else 0.0
