"""Where a ROS 2 graph would stand: a plain zenoh session that reads wolfnav's liveliness tokens the
way zenoh-bridge-ros2dds and rmw_zenoh_cpp do (wolfnav.bus.rosgraph has the formats), and what
services/topics.py says each service should announce."""
from __future__ import annotations

import json
import threading
from collections import Counter, defaultdict

import zenoh

from wolfnav import topics
from wolfnav.bus import rosgraph as rg

Endpoint = tuple[str, str, str, rg.Qos]  # kind MP|MS, ROS topic, type, QoS


def expected(service: str) -> set[Endpoint]:
    """Every endpoint services/topics.py gives `service`; latched keys transient local on both sides."""
    def qos(key: str) -> rg.Qos:
        return rg.LATCHED if topics.topic(key).latched else rg.VOLATILE
    return ({(rg.PUBLISHER, "/" + k, topics.type_of(k), qos(k)) for k in topics.publishes(service)}
            | {(rg.SUBSCRIBER, "/" + k, topics.type_of(k), qos(k)) for k in topics.subscribes(service)})


class RosSide:
    """Collects the ROS 2 liveliness tokens on a router: `tokens` those alive now, `seen` every one
    announced while it listened (a short run has withdrawn them all by the time it is read)."""

    def __init__(self, endpoint: str):
        conf = zenoh.Config()
        conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
        conf.insert_json5("scouting/multicast/enabled", "false")
        conf.insert_json5("timestamping/enabled", "true")
        self.session = zenoh.open(conf)
        self.tokens: set[str] = set()
        self.seen: set[str] = set()
        self.changed = threading.Condition()
        liv = self.session.liveliness()
        self._subs = [liv.declare_subscriber(k, self._on, history=True) for k in ("@ros2_lv/**", "@/**/@ros2_lv/**")]

    def _on(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        with self.changed:
            if sample.kind == zenoh.SampleKind.PUT:
                self.tokens.add(key)
                self.seen.add(key)
            else:
                self.tokens.discard(key)
            self.changed.notify_all()

    def wait(self, done, timeout_s: float = 20.0):
        with self.changed:
            assert self.changed.wait_for(lambda: done(set(self.tokens)), timeout_s), sorted(self.tokens)

    def bridge_routes(self) -> set:
        return {(r.kind, "/" + r.key, r.type, r.qos) for r in bridge_routes(self.tokens)}

    def rmw_entities(self) -> list[rg.RmwEntity]:
        return rmw_entities(self.tokens)

    def close(self) -> None:
        self.session.close()


def bridge_routes(tokens) -> list[rg.BridgeRoute]:
    return [rg.parse_bridge_token(t) for t in tokens if t.startswith("@/")]


def rmw_entities(tokens) -> list[rg.RmwEntity]:
    return [rg.parse_rmw_token(t) for t in tokens if t.startswith("@ros2_lv/")]


def bridge_graph(tokens) -> Counter[frozenset[Endpoint]]:
    """The routes of each session, as a multiset: a bridge token names its session, not its service."""
    by_zid: dict[str, set[Endpoint]] = defaultdict(set)
    for r in bridge_routes(tokens):
        by_zid[r.zid].add((r.kind, "/" + r.key, r.type, r.qos))
    return Counter(frozenset(v) for v in by_zid.values())


def rmw_graph(tokens) -> dict[str, set[Endpoint]]:
    """Node name -> its endpoints, as `ros2 node info` would list them; every endpoint must belong
    to a node token of its session, and a session holds one node."""
    entities = rmw_entities(tokens)
    nodes = {e.zid: e for e in entities if e.kind == rg.NODE}
    names = [e.node for e in entities if e.kind == rg.NODE]
    assert len(nodes) == len(names) == len(set(names)), f"a session with two nodes, or a name twice: {names}"
    graph: dict[str, set[Endpoint]] = {n.node: set() for n in nodes.values()}
    for e in entities:
        if e.kind != rg.NODE:
            assert e.zid in nodes, f"an endpoint of no node: {e}"
            graph[nodes[e.zid].node].add((e.kind, e.topic, e.type, e.qos))
    return graph
