"""What a Node tells a ROS 2 graph about itself, per `--ros-discovery` mode (wolfnav.bus.rosgraph
has the formats):

- `off`: the bare keys of docs/interfaces.md §3, nothing announced.
- `bridge` (the default): the bare keys, and for every publisher and subscriber the liveliness
  token zenoh-bridge-ros2dds announces its routes with, so a bridge in front of a DDS robot
  offers our topics to its ROS 2 nodes at once. A token is one small declaration per endpoint.
- `rmw_zenoh`: rmw_zenoh_cpp's keys `<domain>/<topic>/<type>/<hash>` for the data, an attachment
  on every message, a node token for the service and an endpoint token per publisher and
  subscriber. Latched keys are transient local as rmw_zenoh makes them: an advanced publisher
  with a cache of depth 1, publisher detection and sporadic heartbeats; advanced subscribers
  that detect late publishers, query their caches and recover from heartbeats.
  Subscriptions take any type hash of the type (`*`), so a robot built from another
  definition of the same type is still heard. Keys without a ROS type (our tools') stay bare.

The domain is ROS_DOMAIN_ID, as rmw_zenoh reads it (default 0).
"""
from __future__ import annotations

import itertools
import threading
import time
from functools import lru_cache
from typing import Any

import zenoh
import zenoh.ext as zext

from wolfnav.bus import rosgraph as rg
from wolfnav.schemas import codec

SOURCE_HEARTBEAT_S = 0.5  # rmw_zenoh's SAMPLE_MISS_DETECTION_HEARTBEAT_PERIOD (500 ms)


@lru_cache(maxsize=None)
def type_hash(typename: str) -> str:
    return codec.TYPESTORE.hash_rihs01(typename)


class Discovery:
    """Keys and announcements for one session. `off`: bare keys; subclasses add the rest."""

    mode = "off"

    def __init__(self, session: zenoh.Session, service: str, namespace: str, domain: int = 0):
        self.session, self.service, self.namespace, self.domain = session, service, namespace, domain
        self.zid = str(session.zid())
        self._tokens: list[Any] = []

    # keys
    def data_key(self, key: str, typename: str | None) -> str:
        return f"{self.namespace}/{key}" if self.namespace else key

    def subscription_key(self, key: str, typename: str | None) -> str:
        return self.data_key(key, typename)

    def raw_keyexpr(self, keyexpr: str) -> str:
        """What `subscribe_raw(keyexpr)` below the namespace subscribes to."""
        return f"{self.namespace}/{keyexpr}" if self.namespace else keyexpr

    def bare_key(self, full: str) -> str:
        if self.namespace and full.startswith(self.namespace + "/"):
            return full[len(self.namespace) + 1:]
        return full

    # endpoints
    def declare_publisher(self, key: str, typename: str | None, latched: bool):
        """The publisher of a latched key (None: the node declares a plain one with its own
        options); announced after, as rmw_zenoh does: whoever sees the token finds it there."""
        pub = None
        if latched:
            pub = zext.declare_advanced_publisher(self.session, self.data_key(key, typename),
                                                  # block, not drop: a latched sample is sent once
                                                  # (docs/interfaces.md §3)
                                                  congestion_control=zenoh.CongestionControl.BLOCK,
                                                  **self._cache_options(typename))
        self.announce(rg.PUBLISHER, key, typename, latched)
        return pub

    def declare_subscriber(self, key: str, typename: str | None, on_sample, history: bool, announce: bool = True):
        """announce=False: a second subscriber for a key already announced (Node.refetch)."""
        full = self.subscription_key(key, typename)
        if history:
            sub = zext.declare_advanced_subscriber(self.session, full, on_sample, **self._history_options(typename))
        else:
            sub = self.session.declare_subscriber(full, on_sample)
        if announce:
            self.announce(rg.SUBSCRIBER, key, typename, history)
        return sub

    def _cache_options(self, typename: str | None) -> dict:
        return dict(cache=zext.CacheConfig(max_samples=1), publisher_detection=True)

    def _history_options(self, typename: str | None) -> dict:
        return dict(history=zext.HistoryConfig(detect_late_publishers=True))

    def announce(self, kind: str, key: str, typename: str | None, latched: bool) -> None:
        pass

    def attachment(self, key: str) -> bytes | None:
        """The attachment the next message on `key` carries (None: none)."""
        return None

    def attaches(self, key: str) -> bool:
        return False

    def close(self) -> None:
        for t in self._tokens:
            try:
                t.undeclare()
            except Exception:
                pass
        self._tokens.clear()


class BridgeDiscovery(Discovery):
    mode = "bridge"

    def announce(self, kind: str, key: str, typename: str | None, latched: bool) -> None:
        if typename is None:
            return
        token = rg.bridge_token(self.zid, kind, self.data_key(key, typename), typename,
                                rg.LATCHED if latched else rg.VOLATILE, type_hash(typename))
        self._tokens.append(self.session.liveliness().declare_token(token))


class RmwZenohDiscovery(Discovery):
    mode = "rmw_zenoh"
    NODE_ID = "0"  # one ROS node per session

    def __init__(self, session: zenoh.Session, service: str, namespace: str, domain: int = 0):
        super().__init__(session, service, namespace, domain)
        self.node = rg.node_name(service)
        self.ros_namespace = "/" + namespace if namespace else "/"
        self._ids = itertools.count(1)
        self._lock = threading.Lock()
        self._sources: dict[str, tuple[bytes, itertools.count]] = {}  # key -> (gid, sequence numbers)
        node = rg.RmwEntity(domain, self.zid, self.NODE_ID, self.NODE_ID, rg.NODE, "/", self.ros_namespace, self.node)
        self._tokens.append(session.liveliness().declare_token(rg.rmw_token(node)))

    def data_key(self, key: str, typename: str | None) -> str:
        if typename is None:
            return super().data_key(key, typename)
        return rg.rmw_data_key(self.domain, rg.ros_topic(key, self.namespace), typename, type_hash(typename))

    def subscription_key(self, key: str, typename: str | None) -> str:
        if typename is None:
            return super().data_key(key, typename)
        return rg.rmw_data_key(self.domain, rg.ros_topic(key, self.namespace), typename, "*")

    def raw_keyexpr(self, keyexpr: str) -> str:
        # Every data key of the domain under the namespace; bare_key gives the topic back.
        return "/".join(p for p in (str(self.domain), self.namespace, keyexpr) if p)

    def bare_key(self, full: str) -> str:
        try:
            _, topic, _, _ = rg.parse_rmw_data_key(full)
        except rg.FormatError:
            return super().bare_key(full)
        topic = topic[1:]
        return super().bare_key(topic)

    def _cache_options(self, typename: str | None) -> dict:
        if typename is None:
            return super()._cache_options(typename)
        return dict(cache=zext.CacheConfig(max_samples=rg.LATCHED.depth), publisher_detection=True,
                    sample_miss_detection=zext.MissDetectionConfig(sporadic_heartbeat=SOURCE_HEARTBEAT_S))

    def _history_options(self, typename: str | None) -> dict:
        if typename is None:
            return super()._history_options(typename)
        return dict(subscriber_detection=True, recovery=zext.RecoveryConfig(heartbeat=True),
                    history=zext.HistoryConfig(detect_late_publishers=True, max_samples=rg.LATCHED.depth))

    def announce(self, kind: str, key: str, typename: str | None, latched: bool) -> None:
        if typename is None:
            return
        e = rg.RmwEntity(self.domain, self.zid, self.NODE_ID, str(next(self._ids)), kind, "/", self.ros_namespace,
                         self.node, rg.ros_topic(key, self.namespace), typename, type_hash(typename),
                         rg.LATCHED if latched else rg.VOLATILE)
        token = rg.rmw_token(e)
        self._tokens.append(self.session.liveliness().declare_token(token))
        if kind == rg.PUBLISHER:
            with self._lock:
                self._sources[key] = (rg.gid_of(token), itertools.count(1))

    def attaches(self, key: str) -> bool:
        return key in self._sources

    def attachment(self, key: str) -> bytes | None:
        source = self._sources.get(key)
        if source is None:
            return None
        gid, seq = source
        with self._lock:
            n = next(seq)
        # The source timestamp is wall-clock ns as rmw_zenoh's; nothing of wolfnav's logic reads it.
        return rg.pack_attachment(rg.Attachment(n, time.time_ns(), gid))


_MODES = {"off": Discovery, "bridge": BridgeDiscovery, "rmw_zenoh": RmwZenohDiscovery}


def for_mode(mode: str, session: zenoh.Session, service: str, namespace: str, domain: int = 0) -> Discovery:
    return _MODES[mode](session, service, namespace, domain)
