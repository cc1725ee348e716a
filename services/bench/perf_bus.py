"""Perf part `bus`: publish-to-receive latency between two OS processes for a LaserScan-sized payload.

The publisher (this process) stamps each payload with time.monotonic_ns(), which is the same
clock in every process on Linux; the receiver process (wolfnav.bus.probe latency) subtracts.
Both peers connect to a router on a free loopback port; gossip lets them link directly.
"""
from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
import threading
import time

from wolfnav.bus import BusOptions, Node
from wolfnav.netutil import free_port

PAYLOAD_BYTES = 1504  # a 360-beam LaserScan in CDR


def latency(count: int, period_s: float = 0.0005) -> dict:
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    env = dict(os.environ, WOLFNAV_CONNECT=endpoint)
    env.pop("WOLFNAV_LISTEN", None)
    router = Node("bench-router", BusOptions(listen=[endpoint], mode="router"), strict=False, token=False)
    receiver = subprocess.Popen([sys.executable, "-m", "wolfnav.bus.probe", "latency", "--count", str(count)],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    sender = Node("bench-ping", BusOptions(connect=[endpoint]), strict=False)
    try:
        ready = threading.Event()
        sender.subscribe_raw("bench/ready", lambda k, p, t: ready.set(), history=False)
        if not ready.wait(30):
            raise RuntimeError("latency receiver did not come up")
        pub = sender.raw_publisher("bench/ping", express=True)
        payload = bytearray(PAYLOAD_BYTES)
        sent = 0
        while receiver.poll() is None and sent < count * 3:
            struct.pack_into("<q", payload, 0, time.monotonic_ns())
            pub.put(bytes(payload))
            sent += 1
            time.sleep(period_s)  # a paced stream, as a sensor publishes, not a flood
        out, _ = receiver.communicate(timeout=30)
        return json.loads(out.strip().splitlines()[-1])
    finally:
        if receiver.poll() is None:
            receiver.kill()
        sender.close()
        router.close()


def measure(quick: bool = False) -> list[dict]:
    r = latency(300 if quick else 2000)
    return [{"metric": "publish->receive latency, 1.5 kB, two processes", "median": r["median_us"], "p99": r["p99_us"],
             "unit": "us", "target": "p99 < 1000 us", "note": f"n={r['n']}, max {r['max_us']:.0f} us"}]
