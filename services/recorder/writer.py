"""The files of a wolfnav recording (docs/interfaces.md §4): a rosbag2 (Jazzy) MCAP bag.

- profile `ros2`; one channel per bus key, topic `/` + key (the namespace is left out of the
  topic and kept in the `wolfnav` metadata record as `namespace`); message encoding `cdr` (the
  bus payload as is), schema encoding `ros2msg`, schema name = the type, schema data =
  codec.definition(type);
- each channel's metadata as rosbag2_storage_mcap writes it: `offered_qos_profiles` (transient
  local for the latched keys of services/topics.py) and `topic_type_hash` (RIHS01); the file's
  `rosbag2` metadata record (ROS_DISTRO); see wolfnav.recorder.rosbag2 for the sources followed;
- log_time = when the recorder received the message [ns, wall clock]; publish_time = the send
  time, which the bus does not hand the recorder, so the receive time too (rosbag2's own
  recorder does the same when the middleware gives no source timestamp). The sim time of a
  message is its header stamp, read from the payload (`header_stamp_ns`);
- every channel has a schema: a key whose type is unknown, or a payload that does not decode as
  its type, goes byte for byte into the sidecar `<mcap stem>.undecoded.jsonl` beside the MCAP
  (one JSON object a line: key, log_time_ns, reason, payload_b64), counted in the metadata,
  because rosbag2's reader refuses a whole file over one schemaless channel;
- `tf` and `tf_static` are table keys (the sim's, or a robot's own), recorded with their type
  and the QoS tf2's broadcasters offer (depth 100; latched depth 1);
- cmd_vel is recorded as the type the bus carries (the recorder's --cmd-vel-type, `types`);
- the bag folder: `-o NAME.mcap` writes the MCAP at NAME.mcap (what every wolfnav command and
  the launcher name) and the rosbag2 folder NAME/ holding `metadata.yaml` and NAME_0.mcap, a
  hard link to the same bytes; `-o NAME` (no suffix) writes only the folder, as
  `ros2 bag record -o NAME` does. metadata.yaml is written at finish, as rosbag2 does;
- zstd chunks; `flush()` closes the chunk in progress, so a killed recorder loses at most what
  arrived since the last flush.
"""
from __future__ import annotations

import base64
import json
import logging
import os
import struct
from functools import lru_cache
from pathlib import Path

from mcap.writer import CompressionType, Writer

from wolfnav.schemas import codec
from wolfnav import topics
from wolfnav.recorder import rosbag2

log = logging.getLogger("wolfnav.recorder")

PROFILE = "ros2"
META_NAME = "wolfnav"  # metadata record: namespace, recorder options, anything passed with --meta
COUNTS_NAME = "wolfnav/counts"  # metadata record written at finish: received and written per key
SIDECAR_SUFFIX = ".undecoded.jsonl"

# tf2_ros' TransformBroadcaster offers depth 100 (its latched static one depth 1, as LATCHED).
QOS_OVERRIDES: dict[str, rosbag2.Qos] = {"tf": rosbag2.Qos(depth=100)}


def key_type(key: str, types: dict[str, str] | None = None) -> str | None:
    """The ROS type a key is recorded as: `types`' (cmd_vel's setting), else the table's, else None."""
    if types and key in types:
        return types[key]
    t = topics.TOPICS.get(key)
    return t.type if t is not None else None


def key_qos(key: str) -> rosbag2.Qos:
    if key in QOS_OVERRIDES:
        return QOS_OVERRIDES[key]
    t = topics.TOPICS.get(key)
    return rosbag2.LATCHED if t is not None and t.latched else rosbag2.VOLATILE


@lru_cache(maxsize=None)
def stamp_first(typename: str) -> bool:
    """Whether the CDR body of `typename` starts with a Time (directly or as Header.stamp)."""
    try:
        _, fields = codec.TYPESTORE.fielddefs[typename]
    except KeyError:
        return False
    if not fields:
        return False
    _, (nodetype, spec) = fields[0]
    return int(nodetype) == 2 and spec in ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")


def header_stamp_ns(typename: str, data: bytes) -> int | None:
    """The leading stamp of a CDR payload in ns (int32 sec, uint32 nanosec after the 4-byte
    encapsulation header), or None when the type has none or the bytes are too short."""
    if not stamp_first(typename) or len(data) < 12:
        return None
    sec, nanosec = struct.unpack_from("<iI", data, 4)
    if sec < 0 or nanosec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nanosec


def topic_name(key: str) -> str:
    return "/" + key


def key_of(topic: str) -> str:
    return topic[1:] if topic.startswith("/") else topic


def bag_layout(output: str) -> tuple[Path, Path]:
    """(MCAP path, bag folder) of the recorder's `-o` (see the module docstring)."""
    out = Path(output)
    if out.suffix == ".mcap":
        return out, out.with_suffix("")
    return out / f"{out.name}_0.mcap", out


def recording_paths(output: str | os.PathLike) -> list[Path]:
    """Everything a recording written to `output` occupies (the MCAP, the bag folder, the
    sidecar), for whoever moves or deletes a run: the folder's hard link keeps the bytes alive."""
    mcap_path, folder = bag_layout(os.fspath(output))
    return [p for p in dict.fromkeys((mcap_path, folder, sidecar_path(mcap_path))) if p.exists()]


def sidecar_path(mcap_path: str | os.PathLike) -> Path:
    p = Path(mcap_path)
    return p.with_name(p.stem + SIDECAR_SUFFIX)


class LogWriter:
    """One recording. `write(key, payload, log_time_ns)`, `set_aside(key, payload, log_time_ns,
    reason)`, `flush()`, `finish(counts)`. `types` overrides the table's type of a key (cmd_vel
    as the bus's --cmd-vel-type)."""

    def __init__(self, output: str | os.PathLike, namespace: str = "", meta: dict[str, str] | None = None,
                 chunk_size: int = 1 << 20, types: dict[str, str] | None = None):
        self.types = dict(types or {})
        self.path, self.bag_dir = bag_layout(os.fspath(output))
        self.bag_dir.mkdir(parents=True, exist_ok=True)
        (self.bag_dir / "metadata.yaml").unlink(missing_ok=True)  # an earlier run's, under the same name
        self._file = open(self.path, "wb")
        sidecar_path(self.path).unlink(missing_ok=True)  # an earlier run's, under the same name
        self._bag_file = self._link_into_bag()
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._mcap.start(profile=PROFILE, library="wolfnav recorder")
        self._mcap.add_metadata(rosbag2.METADATA_RECORD, {"ROS_DISTRO": rosbag2.ROS_DISTRO})
        self._mcap.add_metadata(META_NAME, {"namespace": namespace, **(meta or {})})
        self.meta = {"namespace": namespace, **(meta or {})}
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._topics: dict[str, rosbag2.TopicEntry] = {}
        self._first_ns: int | None = None
        self._last_ns: int | None = None
        self._sidecar = None
        self.set_aside_count = 0
        self._finished = False
        self.written = 0

    def key_type(self, key: str) -> str | None:
        return key_type(key, self.types)

    def _link_into_bag(self) -> Path | None:
        """The MCAP's name inside the bag folder (itself when `-o` named the folder)."""
        if self.path.parent == self.bag_dir:
            return self.path
        inside = self.bag_dir / f"{self.bag_dir.name}_0.mcap"
        for stale in (inside, sidecar_path(inside)):  # an earlier run of the same name
            stale.unlink(missing_ok=True)
        try:
            os.link(self.path, inside)
        except OSError as exc:  # a file system without hard links: the bare file is still whole
            log.warning("no bag folder for %s (%s); the MCAP file alone is the recording", self.path, exc)
            return None
        return inside

    def _schema_id(self, typename: str) -> int:
        sid = self._schemas.get(typename)
        if sid is None:
            sid = self._mcap.register_schema(typename, "ros2msg", codec.definition(typename).encode())
            self._schemas[typename] = sid
        return sid

    def channel_id(self, key: str) -> int:
        """The channel of `key`, registered with its schema and rosbag2 metadata on first use."""
        cid = self._channels.get(key)
        if cid is None:
            typename = self.key_type(key)
            if typename is None:
                raise KeyError(f"{key!r} has no known ROS type; set it aside instead")
            qos = (key_qos(key),)
            cid = self._mcap.register_channel(
                topic_name(key), "cdr", self._schema_id(typename),
                {"offered_qos_profiles": rosbag2.qos_yaml(qos), "topic_type_hash": rosbag2.type_hash(typename)})
            self._channels[key] = cid
            self._topics[key] = rosbag2.TopicEntry(topic_name(key), typename, qos)
        return cid

    def write(self, key: str, payload: bytes, log_time_ns: int) -> None:
        """Append one message of a key with a known type (see key_type)."""
        self._mcap.add_message(self.channel_id(key), log_time=log_time_ns, data=payload, publish_time=log_time_ns)
        self._topics[key].count += 1
        self._first_ns = log_time_ns if self._first_ns is None else min(self._first_ns, log_time_ns)
        self._last_ns = log_time_ns if self._last_ns is None else max(self._last_ns, log_time_ns)
        self.written += 1

    def set_aside(self, key: str, payload: bytes, log_time_ns: int, reason: str) -> None:
        """Keep a message that cannot go on a typed channel, in the sidecar file."""
        if self._sidecar is None:
            self._sidecar = open(sidecar_path(self.path), "w", encoding="utf-8")
            if self._bag_file is not None and self._bag_file != self.path:  # the folder's copy, as the MCAP's
                inside = sidecar_path(self._bag_file)
                inside.unlink(missing_ok=True)
                os.link(sidecar_path(self.path), inside)
        line = {"key": key, "log_time_ns": log_time_ns, "reason": reason,
                "payload_b64": base64.b64encode(payload).decode("ascii")}
        self._sidecar.write(json.dumps(line) + "\n")
        self.set_aside_count += 1

    def flush(self) -> None:
        """Close the chunk in progress and push it (and the sidecar) to the OS (not fsync)."""
        if not self._finished:
            self._mcap.flush()
            if self._sidecar is not None:
                self._sidecar.flush()

    def finish(self, counts: dict[str, str] | None = None) -> None:
        """Write the counts metadata, the summary and the index, close the files, and write the
        bag folder's metadata.yaml."""
        if self._finished:
            return
        if counts is not None:
            self._mcap.add_metadata(COUNTS_NAME, counts)
        self._mcap.finish()
        self._finished = True
        self._file.close()
        if self._sidecar is not None:
            self._sidecar.close()
        if self._bag_file is not None:
            self._write_bag_metadata(counts or {})

    def _write_bag_metadata(self, counts: dict[str, str]) -> None:
        start = self._first_ns or 0
        duration = (self._last_ns - start) if self._last_ns is not None else 0
        files = [rosbag2.FileEntry(self._bag_file.name, start, duration, self.written)]
        custom = {f"wolfnav.{k}": v for k, v in self.meta.items()}
        if self.set_aside_count:
            custom["wolfnav.undecoded"] = str(self.set_aside_count)
            custom["wolfnav.undecoded_file"] = sidecar_path(self._bag_file).name  # beside metadata.yaml
        text = rosbag2.bag_metadata_yaml(list(self._topics.values()), files, custom)
        tmp = self.bag_dir / "metadata.yaml.tmp"
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(self.bag_dir / "metadata.yaml")
