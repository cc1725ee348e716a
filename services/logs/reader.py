"""Read a wolfnav MCAP recording, recovering what a killed recorder left.

    log = read_log("logs/run.mcap")            # InputError when it is not an MCAP file
    log.recovered, log.note                    # True (and why) when the index was missing
    for m in log.messages: m.key, m.type, m.data, m.log_time_ns, m.publish_time_ns
    log.decoded("odom")                        # [(Message, decoded msg)] of one key

A finished file is read through its summary and index (`mcap.reader.make_reader`). A file without
them (the recorder was killed, the disk filled up), or whose indexed read fails (a corrupt
chunk), is read as a stream from the start: every chunk that decompresses and passes its CRC is
kept, a corrupt one is skipped and counted, and reading stops at the first record cut short;
`recovered` says so and `note` is the one line a CLI prints on stderr. A file from which not one
message can be read is an InputError (exit 2) naming the reason. Messages come in log_time order
(the order the recorder received them; equal times keep file order).
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Iterable

from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Header, Message as McapMessage, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from wolfnav.schemas import codec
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
    problem: str = ""  # why a recovered file could not be read whole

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
        """Every typed message of `key`, decoded (raw-channel payloads are left out)."""
        out = []
        for m in self.messages:
            if m.key == key and m.type:
                try:
                    out.append((m, m.decode()))
                except codec.DecodeError:
                    continue
        return out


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
        if not log.messages:
            raise InputError(f"no message could be read: {log.problem}", source=path)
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
    except Exception:  # noqa: BLE001  a damaged summary or chunk (ZstdError, CRC, ...): the
        return None  # stream read below gets what can be got, chunk by chunk


def _read_stream(path: str) -> Log:
    channels: dict[int, Channel] = {}
    schemas: dict[int, Schema] = {}
    messages: list[Message] = []
    metadata: dict[str, dict[str, str]] = {}
    profile, header_seen, chunks, bad = "", False, 0, []
    problem = "the file has no summary or index"

    def take(rec) -> None:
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

    with open(path, "rb") as f:
        try:
            # Chunks come out whole, so that one that does not decompress costs only its own messages.
            for rec in StreamReader(f, emit_chunks=True, record_size_limit=1 << 30).records:
                if isinstance(rec, Header):
                    profile, header_seen = rec.profile, True
                elif isinstance(rec, Chunk):
                    chunks += 1
                    try:
                        inner = breakup_chunk(rec, validate_crc=True)
                    except Exception as exc:  # noqa: BLE001  corrupt data, bad CRC, unknown compression
                        bad.append(f"chunk {chunks} ({type(exc).__name__}: {exc})")
                        continue
                    for r in inner:
                        take(r)
                else:
                    take(rec)
        except Exception as exc:  # noqa: BLE001  a record cut short: stop there, keep what came before
            problem = (f"it ends in a truncated record ({type(exc).__name__})" if header_seen
                       else "it holds nothing readable after the MCAP magic (no header record)")
    if bad:
        problem = f"{len(bad)} of {chunks} chunks unreadable, their messages lost: {bad[0]}"
        if len(bad) > 1:
            problem += f" and {len(bad) - 1} more"
    why = "" if bad else " (was the recorder killed?)"
    note = f"{path}: recovered {len(messages)} messages by a streaming read; {problem}{why}"
    if messages:
        last = max(m.log_time_ns for m in messages)
        note += f"; last log_time {last} ns"
    return Log(path, messages, metadata, profile, recovered=True, note=note, problem=problem)
