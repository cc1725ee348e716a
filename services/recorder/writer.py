"""The MCAP layout of a wolfnav recording (docs/interfaces.md §4), written with the `mcap` library.

- profile `ros2`; one channel per bus key, topic `/` + key (the namespace is left out of the
  topic and kept in the `wolfnav` metadata record as `namespace`);
- message encoding `cdr` (the bus payload as is, encapsulation header included), schema encoding
  `ros2msg`, schema name = the type, schema data = codec.definition(type), the rosbag2-style text;
- a key that is not in services/topics.py, or a payload that does not decode as its key's type,
  still goes in, byte for byte, on a schemaless channel (schema id 0, message encoding
  `application/octet-stream`) with channel metadata saying why, so that the typed channels stay
  decodable by every ros2 reader and nothing on the bus is lost;
- log_time = when the recorder received the message [ns, wall clock, Unix epoch];
  publish_time = the message's header stamp [ns, **simulation time**] when its type starts with
  a std_msgs/Header or a builtin_interfaces/Time (every wolfnav type but MarkerArray), else the
  log_time. rosbag2 puts the send time there; ours is the time the message speaks about, which
  is what report and view order by. Consumers that need wall time use log_time.
- zstd chunks; `flush()` closes the chunk in progress and pushes it to the file, so a killed
  recorder loses at most what arrived since the last flush (the recorder flushes every second).
"""
from __future__ import annotations

import struct
from functools import lru_cache
from typing import BinaryIO

from mcap.writer import CompressionType, Writer

from wolfnav.schemas import codec
from wolfnav import topics

PROFILE = "ros2"
RAW_ENCODING = "application/octet-stream"
META_NAME = "wolfnav"  # metadata record: namespace, recorder options, anything passed with --meta
COUNTS_NAME = "wolfnav/counts"  # metadata record written at finish: received and written per key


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


class LogWriter:
    """One MCAP recording. `write(key, payload, log_time_ns)`; `flush()`; `finish(counts)`."""

    def __init__(self, output: str | BinaryIO, namespace: str = "", meta: dict[str, str] | None = None,
                 chunk_size: int = 1 << 20):
        self._file = open(output, "wb") if isinstance(output, str) else output
        self._owns_file = isinstance(output, str)
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._mcap.start(profile=PROFILE, library="wolfnav recorder")
        self._schemas: dict[str, int] = {}
        self._channels: dict[tuple[str, bool], int] = {}
        self._finished = False
        self.written = 0
        self._mcap.add_metadata(META_NAME, {"namespace": namespace, **(meta or {})})

    def _schema_id(self, typename: str) -> int:
        sid = self._schemas.get(typename)
        if sid is None:
            sid = self._mcap.register_schema(typename, "ros2msg", codec.definition(typename).encode())
            self._schemas[typename] = sid
        return sid

    def channel_id(self, key: str, typed: bool = True) -> int:
        """The channel of `key`: typed (its table type) or the raw one (unknown key, bad payload)."""
        t = topics.TOPICS.get(key)
        typed = typed and t is not None
        cid = self._channels.get((key, typed))
        if cid is None:
            if typed:
                cid = self._mcap.register_channel(topic_name(key), "cdr", self._schema_id(t.type))
            else:
                why = "not a key of services/topics.py" if t is None else f"payloads that did not decode as {t.type}"
                cid = self._mcap.register_channel(topic_name(key), RAW_ENCODING, 0,
                                                  {"wolfnav.raw": why})
            self._channels[(key, typed)] = cid
        return cid

    def write(self, key: str, payload: bytes, log_time_ns: int, typed: bool = True) -> None:
        """Append one message; `typed=False` puts it on the key's raw channel."""
        t = topics.TOPICS.get(key)
        stamp = header_stamp_ns(t.type, payload) if (typed and t is not None) else None
        self._mcap.add_message(self.channel_id(key, typed), log_time=log_time_ns, data=payload,
                               publish_time=log_time_ns if stamp is None else stamp)
        self.written += 1

    def flush(self) -> None:
        """Close the chunk in progress and push it to the OS (not fsync)."""
        if not self._finished:
            self._mcap.flush()

    def finish(self, counts: dict[str, str] | None = None) -> None:
        """Write the counts metadata, the summary and the index, close the file."""
        if self._finished:
            return
        if counts is not None:
            self._mcap.add_metadata(COUNTS_NAME, counts)
        self._mcap.finish()
        self._finished = True
        if self._owns_file:
            self._file.close()
