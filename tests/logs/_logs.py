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


def tf_bytes(t_s: float, parent: str = "odom", child: str = "base_link", x: float | None = None) -> bytes:
    """One transform, by default odom -> base_link at odom_bytes(t_s)'s pose, as the sim publishes it."""
    tf = m.transform_stamped(t_s, parent, child, 0.1 * t_s if x is None else x, 0.0, 0.0)
    return codec.encode("tf2_msgs/msg/TFMessage", m.tf_message([tf]))


def small_log(path: str, seconds: float = 2.0, with_tf: bool = False) -> list[tuple[str, bytes, int]]:
    """scan at 10 Hz, odom at 50 Hz, a map, an unknown key at 5 Hz; with_tf, tf with every odom and
    one tf_static; returns what was written."""
    written = [("map", map_bytes(), T0_NS)]
    if with_tf:
        written.append(("tf_static", tf_bytes(0.0, "base_link", "laser", x=0.1), T0_NS))  # the lidar's mount
    for k in range(int(seconds * 50)):
        t = k * 0.02
        ns = T0_NS + int(round(t * 1e9)) + 1000
        written.append(("odom", odom_bytes(t), ns))
        if with_tf:
            written.append(("tf", tf_bytes(t), ns + 500))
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
