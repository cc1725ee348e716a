"""Read a wolfnav MCAP recording, recovering what a killed recorder left.

    log = read_log("logs/run.mcap")            # InputError when it is not an MCAP file
    log.recovered, log.note                    # True (and why) when the index was missing
    for m in log.messages: m.key, m.type, m.data, m.log_time_ns, m.publish_time_ns
    log.decoded("odom")                        # [(Message, decoded msg)] of one key, as the bus checks them
    log.rejected("odom")                       # how many typed ones the bus would have dropped

A finished file is read through its summary and index (`mcap.reader.make_reader`). A file without
them (the recorder was killed, the disk filled up) is read as a stream from the start: every
complete chunk is kept and reading stops at the first record cut short; `recovered` says so and
`note` is the one line a CLI prints on stderr. Messages come in log_time order (the order the
recorder received them; equal times keep file order).
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Iterable

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message as McapMessage, Metadata, Schema
from mcap.stream_reader import StreamReader

from wolfnav.schemas import codec, validate
from wolfnav.errors import InputError
from wolfnav.recorder.writer import COUNTS_NAME, META_NAME, key_of

MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class Message:
    key: str  # bus key, without the namespace
    type: str  # ROS type, "" on a raw channel (unknown key or undecodable payload)
    data: bytes  # the payload as it was on the bus
    log_time_ns: int  # receive time, wall clock
    publish_time_ns: int  # header stamp (sim time) when the type has one, else log_time

    def decode(self) -> Any:
        return codec.decode(self.type, self.data, check_finite=False)


@dataclass
class Log:
    path: str
    messages: list[Message]
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    profile: str = ""
    recovered: bool = False
    note: str = ""

    @property
    def namespace(self) -> str:
        return self.metadata.get(META_NAME, {}).get("namespace", "")

    @property
    def meta(self) -> dict[str, str]:
        """The `wolfnav` metadata record (namespace, --meta of the recorder)."""
        return self.metadata.get(META_NAME, {})

    @property
    def counts(self) -> dict[str, str]:
        """The recorder's received/written counts (absent in a recovered file)."""
        return self.metadata.get(COUNTS_NAME, {})

    def keys(self) -> list[str]:
        return sorted({m.key for m in self.messages})

    def of(self, key: str) -> list[Message]:
        return [m for m in self.messages if m.key == key]

    def decoded(self, key: str) -> list[tuple[Message, Any]]:
        """Every typed message of `key` that a service on the bus would have been handed, decoded:
        the same checks as the bus node (wolfnav.schemas.validate: it decodes, its values are
        finite, its sizes and positions make sense). Raw-channel payloads are left out."""
        out = []
        for m in self.messages:
            if m.key == key and m.type:
                try:
                    out.append((m, validate.decode(m.type, m.data)))
                except codec.DecodeError:
                    continue
        return out

    def rejected(self, key: str) -> int:
        """Typed messages of `key` that `decoded` leaves out (the bus would have dropped them)."""
        return sum(1 for m in self.messages if m.key == key and m.type) - len(self.decoded(key))


def _check_magic(path: str) -> None:
    try:
        with open(path, "rb") as f:
            head = f.read(len(MAGIC))
    except OSError as exc:
        raise InputError(exc.strerror or str(exc), source=path) from None
    if head != MAGIC:
        raise InputError("not an MCAP file (no MCAP magic at the start)", source=path)


def _message(channels: dict[int, Channel], schemas: dict[int, Schema], rec: McapMessage) -> Message | None:
    ch = channels.get(rec.channel_id)
    if ch is None:
        return None
    schema = schemas.get(ch.schema_id)
    typed = schema is not None and ch.message_encoding == "cdr"
    return Message(key_of(ch.topic), schema.name if typed else "", bytes(rec.data), rec.log_time, rec.publish_time)


def read_log(path: str | os.PathLike, keys: Iterable[str] | None = None) -> Log:
    """The whole recording in memory (see the module docstring); `keys` keeps only those."""
    path = os.fspath(path)
    _check_magic(path)
    wanted = set(keys) if keys is not None else None
    log = _read_indexed(path)
    if log is None:
        log = _read_stream(path)
    if wanted is not None:
        log.messages = [m for m in log.messages if m.key in wanted]
    log.messages.sort(key=lambda m: m.log_time_ns)  # stable: equal times keep file order
    return log


def _read_indexed(path: str) -> Log | None:
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is None:
                return None
            header = reader.get_header()
            messages = []
            for schema, channel, rec in reader.iter_messages(log_time_order=False):
                m = _message({channel.id: channel}, {schema.id: schema} if schema else {}, rec)
                if m is not None:
                    messages.append(m)
            metadata = {md.name: dict(md.metadata) for md in reader.iter_metadata()}
            return Log(path, messages, metadata, header.profile)
    except (McapError, EOFError, ValueError, OSError, KeyError, IndexError, AssertionError):
        return None  # a damaged summary: the stream read below gets what can be got


def _read_stream(path: str) -> Log:
    channels: dict[int, Channel] = {}
    schemas: dict[int, Schema] = {}
    messages: list[Message] = []
    metadata: dict[str, dict[str, str]] = {}
    profile = ""
    problem = "the file has no summary or index"
    with open(path, "rb") as f:
        try:
            for rec in StreamReader(f, record_size_limit=1 << 30).records:
                kind = type(rec).__name__
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, McapMessage):
                    m = _message(channels, schemas, rec)
                    if m is not None:
                        messages.append(m)
                elif isinstance(rec, Metadata):
                    metadata[rec.name] = dict(rec.metadata)
                elif kind == "Header":
                    profile = rec.profile
        except Exception as exc:  # a record cut short: stop there, keep what came before
            problem = f"it ends in a truncated record ({type(exc).__name__})"
    note = (f"{path}: recovered {len(messages)} messages by a streaming read; {problem} "
            f"(was the recorder killed?)")
    if messages:
        last = max(m.log_time_ns for m in messages)
        note += f"; last log_time {last} ns"
    return Log(path, messages, metadata, profile, recovered=True, note=note)
