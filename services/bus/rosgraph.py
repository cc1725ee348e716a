"""How a ROS 2 graph sees wolfnav: the liveliness tokens, keys and attachments of
zenoh-bridge-ros2dds and of rmw_zenoh_cpp, formatted and parsed (pure: no zenoh, no clock).

Two ROS 2 set-ups meet wolfnav on zenoh (`--ros-discovery`, docs/interfaces.md §3):

- `bridge`: zenoh-bridge-ros2dds in front of a DDS robot. Bridges announce the routes they serve
  with liveliness tokens `@/<zid>/@ros2_lv/MP|MS/<key>/<type>/<qos>`, and a bridge that sees a
  remote MP (a publisher) creates a DDS writer for its local ROS 2 nodes, one that sees a remote
  MS (a subscriber) a DDS reader. Data stays on the bare key. `/` inside key and type is written
  as `§` so that each is one chunk. QoS is `<K if keyed>:<reliability>:<durability>:<history>,<depth>`
  with DDS enum values (reliability 0 best effort, 1 reliable; durability 0 volatile,
  1 transient local; history 0 keep last, 1 keep all), then `:typehash=RIHS01_...;` (the
  USER_DATA that ROS 2 since Iron puts on every endpoint).
- `rmw_zenoh`: rmw_zenoh_cpp, ROS 2's zenoh middleware. Data goes on
  `<domain>/<topic without leading slash>/<pkg>::msg::dds_::<Name>_/RIHS01_<hash>`, each message
  with an attachment; nodes and endpoints announce themselves with
  `@ros2_lv/<domain>/<zid>/<node id>/<entity id>/<NN|MP|MS|SS|SC>/<enclave>/<namespace>/<node>`
  and, for endpoints, `/<topic>/<type>/<type hash>/<qos>` after it, `/` in names written as
  `%` (an empty namespace or enclave is `%` alone). Its QoS text leaves out what equals
  rmw_zenoh's default (reliable, volatile, keep last 42, infinite durations):
  `<rel>:<dur>:<hist>,<depth>:<deadline s>,<ns>:<lifespan s>,<ns>:<liveliness>,<s>,<ns>` with
  rmw's enums (reliability 1 reliable, 2 best effort; durability 1 transient local, 2 volatile;
  history 1 keep last, 2 keep all). The attachment is 8 bytes sequence number (int64 LE),
  8 bytes source timestamp (ns since the epoch, int64 LE), one byte 16 (the length of what
  follows, zenoh-ext's serialisation of a 16-byte array) and the 16-byte publisher gid.

Read in the sources (formats only; this is our own code):
- ros2/rmw_zenoh, rmw_zenoh_cpp/src/detail/liveliness_utils.cpp at 3411fdec149fe0c932f24d4d79ef908eb81d7482
  (token fields, mangling, qos_to_keyexpr, the topic key), attachment_helpers.cpp at
  534747dca92adf15e1b1b975123037ca278db5ba, qos.cpp at 1322545421bb9f937c9e91bb0d1edceb2d52186f
  (the defaults), rmw_publisher_data.cpp at 3e19ec730c529035a648aec80c0ae0a056943b8c and
  rmw_subscription_data.cpp at a72659a6a65404a4ed43b7f41a6fc514d737e602 (transient local),
  docs/design.md (the examples the tests use).
  The repository snapshot bfc065f8c80cc3bc4d1963dc44ac5a472460903a (2024-10-16) has the same
  token layout and QoS text, but predates the advanced publishers: hence the later file versions.
- eclipse-zenoh/zenoh-plugin-ros2dds at 09d68c049936b7d2642eddb2457b47a19903ebdd,
  zenoh-plugin-ros2dds/src/liveliness_mgt.rs (tokens, `§`, qos_to_key_expr), lib.rs and
  routes_mgr.rs (what a bridge does with a remote announcement), ros2_utils.rs (typehash=).

rmw_zenoh derives a publisher's gid from its token with XXH3-128; we use BLAKE2b-128 of the token
(hashlib, no new dependency): rmw_zenoh only hands the gid on (message info), never checks it.
"""
from __future__ import annotations

import hashlib
import struct
from dataclasses import dataclass

MODES = ("bridge", "rmw_zenoh", "off")
DEFAULT_MODE = "bridge"

PUBLISHER, SUBSCRIBER, NODE = "MP", "MS", "NN"
_RMW_KINDS = ("NN", "MP", "MS", "SS", "SC")

BRIDGE_ADMIN = "@ros2_lv"
RMW_ADMIN = "@ros2_lv"
BRIDGE_SLASH = "§"
RMW_SLASH = "%"
TYPEHASH_PREFIX = "typehash="


class FormatError(ValueError):
    """A token, key or attachment that is not in the format it claims to be."""


@dataclass(frozen=True)
class Qos:
    """The part of a ROS 2 QoS profile the tokens carry. wolfnav offers reliable keep-last; the
    latched keys transient local with depth 1, the others volatile with depth 10 (as recorded)."""
    reliable: bool = True
    transient_local: bool = False
    depth: int = 10
    keep_all: bool = False


VOLATILE = Qos()
LATCHED = Qos(transient_local=True, depth=1)


# --- names --------------------------------------------------------------------------------------
def ros_topic(key: str, namespace: str = "") -> str:
    """The fully qualified ROS 2 topic name of a bus key: `cmd_vel` in `robot1` is /robot1/cmd_vel."""
    return "/" + "/".join(p for p in (namespace.strip("/"), key.strip("/")) if p)


def dds_type(typename: str) -> str:
    """`geometry_msgs/msg/Twist` -> `geometry_msgs::msg::dds_::Twist_` (the name DDS and rmw_zenoh use)."""
    parts = typename.split("/")
    if len(parts) != 3 or not all(parts):
        raise FormatError(f"{typename!r} is not a ROS 2 type name pkg/msg/Name")
    pkg, kind, name = parts
    return f"{pkg}::{kind}::dds_::{name}_"


def ros_type(dds_name: str) -> str:
    """The inverse of dds_type."""
    parts = dds_name.split("::")
    if len(parts) != 4 or parts[2] != "dds_" or not parts[3].endswith("_") or not all(parts):
        raise FormatError(f"{dds_name!r} is not a DDS type name pkg::msg::dds_::Name_")
    return f"{parts[0]}/{parts[1]}/{parts[3][:-1]}"


def node_name(service: str) -> str:
    """The ROS 2 node name a wolfnav service shows: `wolfnav_controller` (letters, digits, _)."""
    return "wolfnav_" + "".join(c if c.isalnum() else "_" for c in service)


# --- zenoh-bridge-ros2dds -------------------------------------------------------------------------
@dataclass(frozen=True)
class BridgeRoute:
    """One route a bridge announces: kind MP or MS, the zenoh key, the ROS type, its QoS and hash."""
    zid: str
    kind: str
    key: str
    type: str
    qos: Qos
    type_hash: str = ""
    keyless: bool = True


def bridge_qos(qos: Qos, keyless: bool = True, type_hash: str = "") -> str:
    text = ("" if keyless else "K") + f":{1 if qos.reliable else 0}:{1 if qos.transient_local else 0}" \
        + f":{1 if qos.keep_all else 0},{qos.depth}"
    return text + (f":{TYPEHASH_PREFIX}{type_hash};" if type_hash else "")


def parse_bridge_qos(text: str) -> tuple[bool, Qos, str]:
    """(keyless, qos, type hash) of a bridge QoS chunk; absent fields are DDS defaults."""
    elts = text.split(":")
    if len(elts) < 4:
        raise FormatError(f"bridge QoS {text!r} has fewer than 4 ':'-separated fields")
    try:
        reliable = elts[1] != "0" if elts[1] else True
        transient = elts[2] not in ("", "0")
        keep_all, depth = False, 1
        if elts[3]:
            kind, _, d = elts[3].partition(",")
            keep_all, depth = kind == "1", int(d)
    except ValueError:
        raise FormatError(f"bridge QoS {text!r}: history is not KIND,DEPTH") from None
    type_hash = ""
    if len(elts) > 4 and elts[4]:
        for prop in elts[4].split(";"):
            if prop.startswith(TYPEHASH_PREFIX):
                type_hash = prop[len(TYPEHASH_PREFIX):]
    return elts[0] == "", Qos(reliable, transient, depth, keep_all), type_hash


def bridge_token(zid: str, kind: str, key: str, typename: str, qos: Qos, type_hash: str = "") -> str:
    """`@/<zid>/@ros2_lv/<MP|MS>/<key>/<type>/<qos>`, the way a bridge announces a route."""
    if kind not in (PUBLISHER, SUBSCRIBER):
        raise FormatError(f"bridge routes are MP or MS, not {kind!r}")
    return "/".join(("@", zid, BRIDGE_ADMIN, kind, key.strip("/").replace("/", BRIDGE_SLASH),
                     typename.replace("/", BRIDGE_SLASH), bridge_qos(qos, True, type_hash)))


def parse_bridge_token(token: str) -> BridgeRoute:
    parts = token.split("/")
    if len(parts) != 7 or parts[0] != "@" or parts[2] != BRIDGE_ADMIN or parts[3] not in (PUBLISHER, SUBSCRIBER):
        raise FormatError(f"{token!r} is not a bridge route token @/<zid>/@ros2_lv/MP|MS/<key>/<type>/<qos>")
    keyless, qos, type_hash = parse_bridge_qos(parts[6])
    return BridgeRoute(parts[1], parts[3], parts[4].replace(BRIDGE_SLASH, "/"),
                       parts[5].replace(BRIDGE_SLASH, "/"), qos, type_hash, keyless)


# --- rmw_zenoh_cpp ----------------------------------------------------------------------------------
RMW_DEFAULT = Qos(reliable=True, transient_local=False, depth=42)  # rmw_zenoh's qos.cpp


def _mangle(name: str) -> str:
    return name.replace("/", RMW_SLASH)


def _demangle(name: str) -> str:
    return name.replace(RMW_SLASH, "/")


def rmw_qos(qos: Qos) -> str:
    """qos_to_keyexpr: only what differs from rmw_zenoh's default is written; durations infinite."""
    d = RMW_DEFAULT
    rel = "" if qos.reliable == d.reliable else ("1" if qos.reliable else "2")
    dur = "" if qos.transient_local == d.transient_local else ("1" if qos.transient_local else "2")
    hist = "" if qos.keep_all == d.keep_all else ("2" if qos.keep_all else "1")
    depth = "" if qos.depth == d.depth else str(qos.depth)
    return f"{rel}:{dur}:{hist},{depth}:,:,:,,"


def parse_rmw_qos(text: str) -> Qos:
    parts = text.split(":")
    if len(parts) < 6 or len(parts[2].split(",")) < 2:
        raise FormatError(f"rmw_zenoh QoS {text!r} is not rel:dur:hist,depth:deadline:lifespan:liveliness")
    hist, depth = parts[2].split(",")[:2]
    if parts[0] not in ("", "0", "1", "2", "3") or parts[1] not in ("", "0", "1", "2", "3") \
            or hist not in ("", "0", "1", "2", "3") or not (depth == "" or depth.isdigit()):
        raise FormatError(f"rmw_zenoh QoS {text!r} has a value outside rmw's enums")
    d = RMW_DEFAULT
    return Qos(reliable=parts[0] != "2", transient_local=parts[1] == "1",
               depth=int(depth) if depth else d.depth, keep_all=hist == "2")


@dataclass(frozen=True)
class RmwEntity:
    """One rmw_zenoh graph entity: a node (kind NN, no topic) or an endpoint of a node."""
    domain: int
    zid: str
    nid: str
    eid: str
    kind: str
    enclave: str
    namespace: str
    node: str
    topic: str = ""
    type: str = ""  # the ROS name, pkg/msg/Name
    type_hash: str = ""
    qos: Qos | None = None


def rmw_token(e: RmwEntity) -> str:
    """The liveliness key of an entity, field for field as liveliness_utils.cpp builds it."""
    if e.kind not in _RMW_KINDS:
        raise FormatError(f"rmw_zenoh entity kind {e.kind!r} is not one of {_RMW_KINDS}")
    head = [RMW_ADMIN, str(e.domain), e.zid, e.nid, e.eid, e.kind,
            _mangle(e.enclave or "/"), _mangle(e.namespace or "/"), _mangle(e.node)]
    if e.kind == NODE:
        return "/".join(head)
    return "/".join(head + [_mangle(e.topic), _mangle(dds_type(e.type)), _mangle(e.type_hash),
                            rmw_qos(e.qos or VOLATILE)])


def parse_rmw_token(token: str) -> RmwEntity:
    parts = token.split("/")
    if len(parts) < 9 or parts[0] != RMW_ADMIN or any(not p for p in parts):
        raise FormatError(f"{token!r} is not an rmw_zenoh liveliness token @ros2_lv/<domain>/<zid>/...")
    if parts[5] not in _RMW_KINDS:
        raise FormatError(f"{token!r}: entity kind {parts[5]!r} is not one of {_RMW_KINDS}")
    if not parts[1].isdigit():
        raise FormatError(f"{token!r}: domain {parts[1]!r} is not a number")
    common = dict(domain=int(parts[1]), zid=parts[2], nid=parts[3], eid=parts[4], kind=parts[5],
                  enclave=_demangle(parts[6]), namespace=_demangle(parts[7]), node=_demangle(parts[8]))
    if parts[5] == NODE:
        if len(parts) != 9:
            raise FormatError(f"{token!r}: a node token has 9 fields, not {len(parts)}")
        return RmwEntity(**common)
    if len(parts) != 13:
        raise FormatError(f"{token!r}: an endpoint token has 13 fields, not {len(parts)}")
    return RmwEntity(**common, topic=_demangle(parts[9]), type=ros_type(_demangle(parts[10])),
                     type_hash=_demangle(parts[11]), qos=parse_rmw_qos(parts[12]))


def rmw_data_key(domain: int, topic: str, typename: str, type_hash: str) -> str:
    """`<domain>/<topic>/<dds type>/<hash>`: where rmw_zenoh puts a topic's messages. `type_hash`
    may be `*` to hear every hash of the type (another distro's definition, or Humble's none)."""
    return f"{domain}/{topic.strip('/')}/{dds_type(typename)}/{type_hash}"


def parse_rmw_data_key(key: str) -> tuple[int, str, str, str]:
    """(domain, ROS topic with its leading slash, ROS type, type hash) of an rmw_zenoh data key."""
    parts = key.split("/")
    if len(parts) < 4 or not parts[0].isdigit():
        raise FormatError(f"{key!r} is not an rmw_zenoh data key <domain>/<topic>/<type>/<hash>")
    return int(parts[0]), "/" + "/".join(parts[1:-2]), ros_type(parts[-2]), parts[-1]


# --- the rmw_zenoh attachment -------------------------------------------------------------------------
GID_SIZE = 16
_ATTACHMENT = struct.Struct("<qqB16s")


@dataclass(frozen=True)
class Attachment:
    sequence_number: int
    source_timestamp_ns: int
    gid: bytes


def pack_attachment(a: Attachment) -> bytes:
    if len(a.gid) != GID_SIZE:
        raise FormatError(f"a gid is {GID_SIZE} bytes, not {len(a.gid)}")
    return _ATTACHMENT.pack(a.sequence_number, a.source_timestamp_ns, GID_SIZE, a.gid)


def unpack_attachment(data: bytes) -> Attachment:
    if len(data) != _ATTACHMENT.size:
        raise FormatError(f"an rmw_zenoh attachment is {_ATTACHMENT.size} bytes, not {len(data)}")
    seq, stamp, n, gid = _ATTACHMENT.unpack(data)
    if n != GID_SIZE:
        raise FormatError(f"an rmw_zenoh attachment's gid length byte is {GID_SIZE}, not {n}")
    return Attachment(seq, stamp, gid)


def gid_of(token: str) -> bytes:
    """A 16-byte gid that names an entity for good: a hash of its liveliness token."""
    return hashlib.blake2b(token.encode(), digest_size=GID_SIZE).digest()
