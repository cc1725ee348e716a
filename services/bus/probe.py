"""A small bus probe run as its own OS process by tests and `bench perf`:

    python -m wolfnav.bus.probe pub --count N KEY...     typed sample messages on each KEY
    python -m wolfnav.bus.probe echo                     answers every valid table message on echo/<key>
    python -m wolfnav.bus.probe latency --count N        receives bench/ping, prints latency stats as JSON
    python -m wolfnav.bus.probe hold SERVICE             holds SERVICE's liveliness token until killed

Bus options come from WOLFNAV_* variables. Each mode prints one JSON line when done.
"""
from __future__ import annotations

import argparse
import json
import struct
import sys
import threading
import time

import numpy as np

from wolfnav.schemas import codec
from wolfnav import topics
from wolfnav.bus import BusOptions, Node
from wolfnav.bus.service import setup_logging


def sample_message(key: str, i: int = 0):
    """A plausible message of the key's table type (used for exchange and garbage tests)."""
    from wolfnav.schemas import messages as m

    t = 0.1 * i
    typename = topics.type_of(key)
    if typename == "rosgraph_msgs/msg/Clock":
        return m.clock(t)
    if typename == "nav_msgs/msg/Odometry":
        return m.odometry(t, 1.0 + i, 2.0, 0.3, 0.5, 0.1)
    if typename == "sensor_msgs/msg/LaserScan":
        r = np.full(360, np.inf, dtype=np.float32)
        r[::7] = 2.5
        return m.laser_scan(t, r, -np.pi, 2 * np.pi / 360, 0.05, 8.0, 0.1)
    if typename == "geometry_msgs/msg/TwistStamped":
        return m.twist_stamped(t, 0.5, 0.1)
    if typename == "nav_msgs/msg/OccupancyGrid":
        data = np.zeros((40, 60), dtype=np.int8)
        data[10:20, 10:20] = 100
        return m.occupancy_grid(t, data, 0.05, (-1.0, -1.0))
    if typename == "geometry_msgs/msg/PoseStamped":
        return m.pose_stamped(t, 10.0, 10.0, 0.0)
    if typename == "nav_msgs/msg/Path":
        return m.path(t, [[0, 0], [2, 3], [10, 10]])
    if typename == "visualization_msgs/msg/MarkerArray":
        return m.marker_array([m.marker(t, 0, "circle", 3, 3, 0, 1, 1), m.marker(t, 1, "box", 8, 5, 0.2, 0.8, 0.8)])
    if typename == "rcl_interfaces/msg/Log":
        return m.log(t, "probe", f"hello {i}")
    if typename == "tf2_msgs/msg/TFMessage":
        return m.tf_message([m.transform_stamped(t, "odom", "base_link", 1.0 + i, 2.0, 0.3)])
    cls = codec.msg_class(typename)
    return _default_instance(cls, typename, t)


def _default_instance(cls, typename: str, t: float):
    """Zero-filled instance of a custom type (wolfnav_msgs), built from its field definitions."""
    from wolfnav.schemas import messages as m

    _, fields = codec.TYPESTORE.fielddefs[typename]
    kw = {}
    for name, (nodetype, spec) in fields:
        nodetype = int(nodetype)
        if nodetype == 1:
            kw[name] = {"string": "", "bool": False}.get(spec[0], 0.0 if "float" in spec[0] else 0)
        elif nodetype == 2 and spec == "std_msgs/msg/Header":
            kw[name] = m.header(t)
        elif nodetype == 4:
            elem = spec[0][1][0] if int(spec[0][0]) == 1 else None
            kw[name] = [] if elem in (None, "string") else np.zeros(0, dtype=np.float64 if elem == "float64" else elem)
        else:
            raise TypeError(f"no sample for field {name} of {typename}")
    return cls(**kw)


def _node(service: str, token: bool = True) -> Node:
    return Node(service, BusOptions.from_args(None), strict=False, token=token)


def cmd_pub(args) -> dict:
    node = _node("probe-pub")
    pubs = {k: node.publisher(k) for k in args.keys}
    for p in pubs.values():
        p.wait_matched(10.0)
    for i in range(args.count):
        for k, p in pubs.items():
            p.put(sample_message(k, i))
    time.sleep(0.2)  # let the last samples leave the socket before the session closes
    node.close()
    return {"sent": {k: p.count for k, p in pubs.items()}}


def cmd_echo(args) -> dict:
    node = _node("probe-echo", token=False)
    node.install_signal_handlers()
    echo = {k: node.raw_publisher(f"echo/{k}") for k in topics.TOPICS}
    for k in topics.TOPICS:
        node.subscribe(k)
    # alive only once subscribed: a publisher that waits for this token and then matches on some
    # other subscriber (a test's `**`) would otherwise publish before the echo listens
    node.declare_alive()
    while not node.stop.is_set():
        ev = node.next_event(0.1)
        if ev is not None:
            with node.guard(ev.key):
                echo[ev.key].put(codec.encode(topics.type_of(ev.key), ev.msg))
    out = {"dropped": dict(node.dropped), "received": dict(node.received)}
    node.close()
    return out


def cmd_latency(args) -> dict:
    node = _node("probe-latency")
    node.install_signal_handlers()
    lat: list[int] = []
    done = threading.Event()
    ready = node.raw_publisher("bench/ready")

    def on_ping(key: str, payload: bytes, recv_ns: int) -> None:
        (sent_ns,) = struct.unpack_from("<q", payload, 0)
        lat.append(recv_ns - sent_ns)
        if len(lat) >= args.count:
            done.set()

    node.subscribe_raw("bench/ping", on_ping, history=False)
    while not done.is_set() and not node.stop.is_set():
        ready.put(b"1")  # until the pinger has seen us
        done.wait(0.05)
    a = np.asarray(lat, dtype=float) / 1e3
    node.close()
    return {"n": int(a.size), "median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)),
            "max_us": float(a.max())}


def cmd_hold(args) -> dict:
    node = Node(args.service, BusOptions.from_args(None), strict=False)
    node.install_signal_handlers()
    print(json.dumps({"holding": args.service}), flush=True)
    node.wait_stopped()
    node.close()
    return {"released": args.service}


def main(argv=None) -> int:
    setup_logging("probe")
    p = argparse.ArgumentParser(prog="python -m wolfnav.bus.probe")
    sub = p.add_subparsers(dest="mode", required=True)
    sp = sub.add_parser("pub"); sp.add_argument("keys", nargs="+"); sp.add_argument("--count", type=int, default=10)
    sub.add_parser("echo")
    sl = sub.add_parser("latency"); sl.add_argument("--count", type=int, default=2000)
    sh = sub.add_parser("hold"); sh.add_argument("service")
    args = p.parse_args(argv)
    out = {"pub": cmd_pub, "echo": cmd_echo, "latency": cmd_latency, "hold": cmd_hold}[args.mode](args)
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
