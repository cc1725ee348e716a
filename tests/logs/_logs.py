"""A tiny recording built in code, and message bytes for the log tests."""
from __future__ import annotations

import numpy as np

from wolfnav.schemas import codec
from wolfnav.schemas import messages as m
from wolfnav.recorder.core import Recorder
from wolfnav.recorder.writer import LogWriter

T0_NS = 1_700_000_000 * 1_000_000_000


def scan_bytes(t_s: float, beams: int = 360) -> bytes:
    ranges = np.linspace(0.5, 7.5, beams)
    return codec.encode("sensor_msgs/msg/LaserScan", m.laser_scan(t_s, ranges, -np.pi, 2 * np.pi / beams, 0.05, 8.0, 0.1))


def odom_bytes(t_s: float) -> bytes:
    return codec.encode("nav_msgs/msg/Odometry", m.odometry(t_s, 0.1 * t_s, 0.0, 0.0, 0.1, 0.0))


def map_bytes() -> bytes:
    data = np.zeros((20, 30), np.int8)
    data[5:8, 10:12] = 100
    return codec.encode("nav_msgs/msg/OccupancyGrid", m.occupancy_grid(0.0, data, 0.1, (-1.0, -1.0)))


def small_log(path: str, seconds: float = 2.0) -> list[tuple[str, bytes, int]]:
    """scan at 10 Hz, odom at 50 Hz, a map, an unknown key at 5 Hz; returns what was written."""
    written = [("map", map_bytes(), T0_NS)]
    for k in range(int(seconds * 50)):
        t = k * 0.02
        ns = T0_NS + int(round(t * 1e9)) + 1000
        written.append(("odom", odom_bytes(t), ns))
        if k % 5 == 0:
            written.append(("scan", scan_bytes(t), ns + 1000))
        if k % 10 == 0:
            written.append(("not/in/the/table", b"opaque %d" % k, ns + 2000))
    rec = Recorder(LogWriter(path, "robot1", {"robot_radius_m": "0.2"}))
    for key, data, ns in written:
        rec.received[key] += 1
        rec.on_message(key, data, ns)
    rec.finish()
    return written
