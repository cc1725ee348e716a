"""Perf part `codec`: encode and decode time per message for each acceptance type."""
from __future__ import annotations

import time

import numpy as np

from wolfnav.schemas import codec, messages as m
from wolfnav.bench.report import percentiles
from wolfnav.bus.probe import sample_message

KEYS = ["clock", "odom", "scan", "cmd_vel", "map", "goal_pose", "plan", "sim/obstacles"]
TARGET_US = {"sensor_msgs/msg/LaserScan": 20.0}


def _timed(fn, n: int) -> list[float]:
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def measure(quick: bool = False) -> list[dict]:
    from wolfnav import topics

    n = 300 if quick else 5000
    rows = []
    for key in KEYS:
        typename = topics.type_of(key)
        msg = sample_message(key, 1)
        if key == "map":  # a realistic map: 12 m x 12 m at 0.05 m
            msg = m.occupancy_grid(0.0, np.zeros((240, 240), np.int8), 0.05, (-1.0, -1.0))
        data = codec.encode(typename, msg)
        for op, fn in (("encode", lambda: codec.encode(typename, msg)), ("decode", lambda: codec.decode(typename, data))):
            fn()
            p = percentiles(_timed(fn, n))
            target = TARGET_US.get(typename)
            rows.append({"metric": f"{op} {typename.split('/')[-1]}", "median": p["median"], "p99": p["p99"],
                         "unit": "us", "target": f"< {target:g} us" if target else "",
                         "note": f"{len(data)} B"})
    return rows
