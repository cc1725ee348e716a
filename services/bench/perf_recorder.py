"""Perf part `recorder`: how many LaserScan-sized messages per second the recorder takes from another
process, with nothing lost, and what it costs the bus's latency.

Processes: a `wolfnav router` on a free loopback port, `wolfnav recorder`, and a publisher process
(`python -c`, below) sending N 360-beam scans (1504 bytes) as fast as zenoh takes them (congestion
control BLOCK, so the publisher is slowed rather than dropping). Throughput is N over the span of
the recorded log_times; the file must hold exactly N. Target: > 5,000 messages/s.

Latency: a ping/pong pair over the router (a small odom-sized payload echoed back), round trip /2,
with and without the recorder subscribed to everything.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

from wolfnav.bench.report import percentiles
from wolfnav.netutil import free_port, stop_process_group, wait_port

PUBLISHER = r"""
import sys, time, numpy as np, zenoh
from wolfnav.schemas import codec, messages as m
from wolfnav.bus import BusOptions
from wolfnav.bus.node import Node
ep, n, beams = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
node = Node("bench-pub", BusOptions(connect=[ep]), strict=False)
pub = node.session.declare_publisher("scan", congestion_control=zenoh.CongestionControl.BLOCK)
while not pub.matching_status.matching:
    time.sleep(0.005)
data = codec.encode("sensor_msgs/msg/LaserScan", m.laser_scan(0.0, np.linspace(0.5, 7.5, beams), -3.14159, 6.28318 / max(beams, 1), 0.05, 8.0, 0.1))
t0 = time.perf_counter()
for _ in range(n):
    pub.put(data)
print(len(data), time.perf_counter() - t0, flush=True)
node.close()
"""

PONGER = r"""
import sys, zenoh
from wolfnav.bus import BusOptions
from wolfnav.bus.node import Node
node = Node("bench-pong", BusOptions(connect=[sys.argv[1]]), strict=False)
pub = node.session.declare_publisher("bench/pong", express=True)
sub = node.session.declare_subscriber("bench/ping", lambda s: pub.put(s.payload.to_bytes()))
print("ready", flush=True)
sys.stdin.read()
node.close()
"""


def _spawn(args: list[str], **kw) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    env.pop("WOLFNAV_LISTEN", None)
    return subprocess.Popen([sys.executable, *args], env=env, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)


def _recorded(path: str, n: int, timeout_s: float) -> int:
    from wolfnav.logs.reader import read_log
    deadline = time.monotonic() + timeout_s
    got = 0
    while time.monotonic() < deadline:
        try:
            got = len(read_log(path, keys=["scan"]).messages)
        except Exception:
            got = 0
        if got >= n:
            break
        time.sleep(0.2)
    return got


def throughput(endpoint: str, n: int, folder: str, beams: int = 360, timeout_s: float = 120.0) -> dict:
    """n LaserScans of `beams` beams (360: 1504 bytes; 4 bytes a beam) from a publisher process
    into a fresh recorder: the recorded rate over the log_time span, and how many arrived."""
    from wolfnav.logs.reader import read_log
    path = os.path.join(folder, f"throughput-{beams}.mcap")
    rec = _spawn(["-m", "wolfnav.cli", "recorder", "-o", path, "--connect", endpoint])
    pub = None
    try:
        pub = _spawn(["-c", PUBLISHER, endpoint, str(n), str(beams)])
        out, err = pub.communicate(timeout=timeout_s)
        size, send_s = out.split()
        _recorded(path, n, timeout_s=30.0)
    finally:  # a publisher that hangs or fails leaves neither it nor the recorder behind
        if pub is not None and pub.poll() is None:
            stop_process_group(pub)
        rc = stop_process_group(rec)
    log = read_log(path, keys=["scan"])
    times = [m.log_time_ns for m in log.messages]
    span = (max(times) - min(times)) * 1e-9 if len(times) > 1 else float("nan")
    return {"rate": (len(times) - 1) / span, "recorded": len(times), "sent": n, "bytes": int(size),
            "send_s": float(send_s), "exit": rc}


def latency(endpoint: str, n: int, with_recorder: bool, folder: str) -> dict:
    from wolfnav.bus import BusOptions
    from wolfnav.bus.node import Node
    rec = _spawn(["-m", "wolfnav.cli", "recorder", "-o", os.path.join(folder, "latency.mcap"),
                  "--connect", endpoint]) if with_recorder else None
    pong = _spawn(["-c", PONGER, endpoint], stdin=subprocess.PIPE)
    pong.stdout.readline()
    node = Node("bench-ping", BusOptions(connect=[endpoint]), strict=False)
    import threading
    got: list[int] = []
    arrived = threading.Event()

    def on_pong(_sample) -> None:
        got.append(time.perf_counter_ns())
        arrived.set()

    node.session.declare_subscriber("bench/pong", on_pong)
    ping = node.session.declare_publisher("bench/ping", express=True)
    payload = bytes(720)  # an Odometry's size
    samples = []
    try:
        while not ping.matching_status.matching:
            time.sleep(0.005)
        for i in range(n + 20):
            before = len(got)
            arrived.clear()
            t0 = time.perf_counter_ns()
            ping.put(payload)
            arrived.wait(1.0)  # not a spin: the callback needs the GIL
            if len(got) > before and i >= 20:  # the first 20: warm-up
                samples.append((got[-1] - t0) * 1e-9 / 2)
            time.sleep(0.002)
    finally:
        node.close()
        pong.stdin.close()
        stop_process_group(pong)
        if rec is not None:
            stop_process_group(rec)
    return percentiles(samples)


def measure(quick: bool) -> list[dict]:
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    router = _spawn(["-m", "wolfnav.cli", "router", "--listen", endpoint])
    rows = []
    try:
        wait_port(port)
        with tempfile.TemporaryDirectory() as folder:
            n = 5000 if quick else 30000
            t = throughput(endpoint, n, folder)
            lost = t["sent"] - t["recorded"]
            rows.append({"metric": "recorder throughput, 360-beam LaserScan from another process",
                         "value": t["rate"], "unit": "msg/s", "target": "> 5000",
                         "note": f"{t['recorded']}/{t['sent']} recorded ({lost} lost), {t['bytes']} B each, "
                                 f"publisher {t['sent'] / t['send_s']:.0f} msg/s, recorder exit {t['exit']}"})
            k = 200 if quick else 2000
            base = latency(endpoint, k, False, folder)
            with_rec = latency(endpoint, k, True, folder)
            for name, p in (("without recorder", base), ("with recorder", with_rec)):
                rows.append({"metric": f"bus latency (ping/pong RTT/2), {name}", "median": p["median"],
                             "p99": p["p99"], "unit": "µs", "note": f"n={p['n']}, 720 B via the router"})
    finally:
        stop_process_group(router)
    return rows
