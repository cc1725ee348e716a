"""What rosbag2 (Jazzy) writes around the messages, so `ros2 bag` takes our recordings as its own.

Followed, read in ros2/rosbag2's source (our own code, not a port):
- rosbag2_storage/src/rosbag2_storage/qos.cpp: a channel's QoS is a YAML *sequence* of offered
  profiles (one per publisher), each a map history, depth, reliability, durability, deadline,
  lifespan, liveliness, liveliness_lease_duration, avoid_ros_namespace_conventions; from bag
  version 9 the policies are words (`keep_last`, `reliable`, `transient_local`, `automatic`),
  the durations maps `sec`/`nsec`, "infinite" being RMW_DURATION_INFINITE (9223372036 s,
  854775807 ns); serialised with yaml-cpp's block style, which `qos_yaml` reproduces.
- rosbag2_storage_mcap/src/mcap_storage.cpp: every channel carries the metadata
  `offered_qos_profiles` (that text) and `topic_type_hash` (the RIHS01 type description hash);
  the file carries a metadata record named `rosbag2` with `ROS_DISTRO`; log_time is the receive
  time and publish_time the send time (Jazzy's recv_timestamp / send_timestamp).
- rosbag2_storage's metadata_io (bag version 9): `metadata.yaml` in the bag folder, the
  `rosbag2_bagfile_information` map that `bag_metadata_yaml` writes.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from wolfnav.schemas import codec

BAG_VERSION = 9
ROS_DISTRO = "jazzy"
STORAGE_ID = "mcap"
METADATA_RECORD = "rosbag2"  # the MCAP metadata record rosbag2_storage_mcap writes
INFINITE = (9223372036, 854775807)  # RMW_DURATION_INFINITE as sec, nsec


@dataclass(frozen=True)
class Qos:
    """One offered profile: what a publisher of the key offers on a ROS 2 graph."""
    durability: str = "volatile"  # or "transient_local" (latched keys)
    depth: int = 10
    reliability: str = "reliable"
    history: str = "keep_last"


VOLATILE = Qos()
LATCHED = Qos("transient_local", depth=1)  # a late joiner gets the last sample, as our bus cache


def _qos_lines(q: Qos, indent: str) -> list[str]:
    """The profile as yaml-cpp block lines, the first one starting with `- `."""
    def duration(name: str) -> list[str]:
        return [f"{name}:", f"  sec: {INFINITE[0]}", f"  nsec: {INFINITE[1]}"]
    body = [f"history: {q.history}", f"depth: {q.depth}", f"reliability: {q.reliability}",
            f"durability: {q.durability}", *duration("deadline"), *duration("lifespan"),
            "liveliness: automatic", *duration("liveliness_lease_duration"),
            "avoid_ros_namespace_conventions: false"]
    return [indent + ("- " if i == 0 else "  ") + line for i, line in enumerate(body)]


def qos_yaml(profiles: tuple[Qos, ...] = (VOLATILE,)) -> str:
    """The `offered_qos_profiles` channel metadata text (yaml-cpp's Dump has no final newline)."""
    return "\n".join(line for q in profiles for line in _qos_lines(q, ""))


@lru_cache(maxsize=None)
def type_hash(typename: str) -> str:
    """RIHS01 hash of the type's description (REP 2011), as rosbag2 stores it per topic."""
    return codec.TYPESTORE.hash_rihs01(typename)


@dataclass
class TopicEntry:
    name: str
    type: str
    qos: tuple[Qos, ...]
    count: int = 0


@dataclass
class FileEntry:
    path: str  # relative to the bag folder
    start_ns: int
    duration_ns: int
    count: int


def bag_metadata_yaml(topics: list[TopicEntry], files: list[FileEntry],
                      custom: dict[str, str] | None = None) -> str:
    """metadata.yaml of a bag folder (version 9, storage mcap, no message compression)."""
    start = min((f.start_ns for f in files if f.count), default=0)
    end = max((f.start_ns + f.duration_ns for f in files if f.count), default=start)
    out = ["rosbag2_bagfile_information:", f"  version: {BAG_VERSION}", f"  storage_identifier: {STORAGE_ID}",
           "  duration:", f"    nanoseconds: {end - start}",
           "  starting_time:", f"    nanoseconds_since_epoch: {start}",
           f"  message_count: {sum(f.count for f in files)}", "  topics_with_message_count:"]
    for t in topics:
        out += ["    - topic_metadata:", f"        name: {t.name}", f"        type: {t.type}",
                "        serialization_format: cdr", "        offered_qos_profiles:"]
        out += _qos_block(t.qos, "          ")
        out += [f"        type_description_hash: {type_hash(t.type)}", f"      message_count: {t.count}"]
    if not topics:
        out[-1] += " []"
    out += ['  compression_format: ""', '  compression_mode: ""', "  relative_file_paths:"]
    out += [f"    - {f.path}" for f in files]
    out += ["  files:"]
    for f in files:
        out += [f"    - path: {f.path}", "      starting_time:", f"        nanoseconds_since_epoch: {f.start_ns}",
                "      duration:", f"        nanoseconds: {f.duration_ns}", f"      message_count: {f.count}"]
    if custom:
        out += ["  custom_data:"] + [f"    {k}: {_quoted(v)}" for k, v in sorted(custom.items())]
    else:
        out += ["  custom_data: ~"]
    out += [f"  ros_distro: {ROS_DISTRO}"]
    return "\n".join(out) + "\n"


def _qos_block(profiles: tuple[Qos, ...], indent: str) -> list[str]:
    return [line for q in profiles for line in _qos_lines(q, indent)]


def _quoted(value: str) -> str:
    """A YAML double-quoted scalar (custom_data values are free text such as scenario paths)."""
    return '"' + value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
