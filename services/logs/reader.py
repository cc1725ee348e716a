"""Read a recording, a bare MCAP file or a rosbag2 bag folder, recovering what a killed recorder left.

    log = read_log("logs/run.mcap")            # or "logs/run" (the bag folder), InputError when neither
    log.recovered, log.note                    # True (and why) when the index was missing
    for m in log.messages: m.key, m.type, m.data, m.log_time_ns, m.publish_time_ns, m.stamp_ns
    log.decoded("odom")                        # [(Message, decoded msg)] of one key, as the bus checks them
    log.rejected()                             # per key, how many typed ones the bus would have dropped
    log.iter_decoded()                         # every typed message, decoded and checked, in log_time order

A bag folder is read as rosbag2 reads it: metadata.yaml's relative_file_paths, in order (a split
bag has several), MCAP or sqlite3 (.db3, through rosbags) files; a folder without metadata.yaml
(its recorder was killed before writing it) is read from its `*.mcap` files in index order. The
payloads a recorder set aside (`<file>.undecoded.jsonl`, docs/interfaces.md §4) come back as
messages with type "". A plain geometry_msgs/Twist comes out of `decoded` as a TwistStamped
stamped with the sim time last seen (clock or odom), so report and view take either cmd_vel type.

A finished file is read through its summary and index (`mcap.reader.make_reader`). A file without
them (the recorder was killed, the disk filled up), or whose indexed read fails (a corrupt
chunk), is read as a stream from the start: every chunk that decompresses and passes its CRC is
kept, a corrupt one is skipped and counted, and reading stops at the first record cut short;
`recovered` says so and `note` is the one line a CLI prints on stderr. A file from which not one
message can be read is an InputError (exit 2) naming the reason. Messages come in log_time order
(the order the recorder received them; equal times keep file order).
"""
from __future__ import annotations

import base64
import binascii
import json
import os
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator

from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Header, Message as McapMessage, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from wolfnav.schemas import codec, validate
from wolfnav.schemas import messages as msgs
from wolfnav.errors import InputError
from wolfnav import topics
from wolfnav.recorder.writer import COUNTS_NAME, META_NAME, header_stamp_ns, key_of, sidecar_path

MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class Message:
    key: str  # bus key, without the namespace
    type: str  # ROS type, "" for a payload set aside (unknown key or undecodable payload)
    data: bytes  # the payload as it was on the bus
    log_time_ns: int  # receive time, wall clock
    publish_time_ns: int  # send time as recorded (ours: the receive time, as rosbag2's)

    def decode(self) -> Any:
        return codec.decode(self.type, self.data, check_finite=False)

    @property
    def stamp_ns(self) -> int | None:
        """The header stamp (sim time) when the type starts with one."""
        return header_stamp_ns(self.type, self.data) if self.type else None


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
        """Every typed message of `key` that a service on the bus would have been handed, decoded
        (see iter_decoded); payloads set aside are left out."""
        # Only this key is decoded (and clock and odom, for a Twist's stamp): a caller asking for
        # several keys in turn (report, the bench judge) decodes each message once, not once per key.
        twist = any(m.key == key and m.type == topics.TWIST for m in self.messages)
        subset = [m for m in self.messages if m.key == key or (twist and m.key in ("clock", "odom"))]
        return [(m, msg) for m, msg in _decoded(subset) if m.key == key]

    def rejected(self) -> Counter[str]:
        """Per key, the typed messages that `decoded` leaves out (the bus would have dropped them)."""
        typed = Counter(m.key for m in self.messages if m.type)
        typed.subtract(m.key for m, _ in self.iter_decoded())
        return +typed

    def iter_decoded(self) -> Iterator[tuple[Message, Any]]:
        """Every typed message that passes the bus node's checks (wolfnav.schemas.validate: it
        decodes, its values are finite, its sizes and positions make sense), in log order; a
        Twist comes as a TwistStamped whose stamp is the latest clock or odom stamp before it (a
        Twist carries none)."""
        return _decoded(self.messages)


def _decoded(messages: Iterable[Message]) -> Iterator[tuple[Message, Any]]:
    """Log.iter_decoded over these messages."""
    sim_ns = 0
    for m in messages:
        if not m.type:
            continue
        try:
            msg = validate.decode(m.type, m.data)
        except codec.DecodeError:
            continue
        if m.key in ("clock", "odom") and m.stamp_ns is not None:
            sim_ns = m.stamp_ns
        if m.type == topics.TWIST:
            msg = msgs.stamped_twist(msg, sim_ns)
        yield m, msg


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
    if os.path.isdir(path):
        log = _read_bag_folder(path)
    else:
        log = _read_file(path)
    if keys is not None:
        wanted = set(keys)
        log.messages = [m for m in log.messages if m.key in wanted]
    log.messages.sort(key=lambda m: m.log_time_ns)  # stable: equal times keep file order
    return log


def _read_file(path: str) -> Log:
    """One storage file: MCAP (ours or anyone's) or a rosbag2 sqlite3 file, with its sidecar."""
    if path.endswith(".db3"):
        return _read_db3(path)
    _check_magic(path)
    log = _read_indexed(path)
    if log is None:
        log = _read_stream(path)
        if not log.messages:
            raise InputError(f"no message could be read: {log.problem}", source=path)
    log.messages += _read_sidecar(path)
    return log


_INDEX = re.compile(r"_(\d+)\.mcap$")


def _read_bag_folder(folder: str) -> Log:
    meta_path = Path(folder) / "metadata.yaml"
    if meta_path.is_file():
        files = [Path(folder) / Path(p).name for p in _relative_file_paths(meta_path)]
        missing = [str(f) for f in files if not f.exists()]
        if missing:
            raise InputError(f"files listed in metadata.yaml are missing: {', '.join(missing)}", source=folder)
    else:  # the recorder died before writing metadata.yaml: take the MCAP files it left
        files = sorted(Path(folder).glob("*.mcap"),
                       key=lambda p: (int(m.group(1)) if (m := _INDEX.search(p.name)) else 0, p.name))
        if not files:
            raise InputError("neither metadata.yaml nor *.mcap files: not a rosbag2 bag folder", source=folder)
    parts = [_read_file(str(f)) for f in files]
    log = Log(folder, [m for p in parts for m in p.messages], profile=parts[0].profile if parts else "")
    for p in parts:
        log.metadata.update(p.metadata)
    notes = [p.note for p in parts if p.recovered]
    log.recovered = bool(notes)
    log.note = "; ".join(notes)
    return log


def _relative_file_paths(meta_path: Path) -> list[str]:
    from ruamel.yaml import YAML, YAMLError

    try:
        info = YAML(typ="safe").load(meta_path.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        paths = [str(p) for p in info["relative_file_paths"]]
    except (OSError, YAMLError, KeyError, TypeError) as exc:
        raise InputError(f"not a rosbag2 metadata file ({type(exc).__name__}: {exc})",
                         source=str(meta_path), field="relative_file_paths") from None
    if not paths:
        raise InputError("lists no files", source=str(meta_path), field="relative_file_paths")
    return paths


def _read_db3(path: str) -> Log:
    """A rosbag2 sqlite3 storage file (rosbags' Writer default), through rosbags' reader."""
    from rosbags.rosbag2 import Reader
    from rosbags.rosbag2.errors import ReaderError

    try:
        with Reader(path) as reader:
            messages = [Message(key_of(c.topic), c.msgtype, bytes(raw), t, t) for c, t, raw in reader.messages()]
    except (ReaderError, OSError) as exc:
        raise InputError(f"not a readable rosbag2 sqlite3 file: {exc}", source=path) from None
    return Log(path, messages)


def _read_sidecar(mcap_path: str) -> list[Message]:
    """The payloads the recorder set aside beside this file; a line cut short ends the read."""
    path = sidecar_path(mcap_path)
    if not path.is_file():
        return []
    out = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            try:
                rec = json.loads(line)
                data = base64.b64decode(rec["payload_b64"], validate=True)
                out.append(Message(str(rec["key"]), "", data, int(rec["log_time_ns"]), int(rec["log_time_ns"])))
            except (ValueError, KeyError, TypeError, binascii.Error):
                break  # a killed recorder's last line
    return out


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
