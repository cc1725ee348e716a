"""`wolfnav bench perf --only control`: one IDWA control step, 360 beams, cluttered scan, default sampling."""
from __future__ import annotations

import math
import time

import numpy as np

from services.bench.report import percentiles
from services.controller import ControllerConfig, Input, Scan, make_controller

TARGET_P99_MS = 5.0


def cluttered_scan(rng: np.random.Generator, beams: int = 360) -> Scan:
    """A room 8 m across with a dozen discs around the robot (ray-cast), a few beams without return."""
    ang = -math.pi + 2 * math.pi / beams * np.arange(beams)
    d = np.stack((np.cos(ang), np.sin(ang)), axis=1)
    ranges = np.minimum(4.0 / np.maximum(np.abs(d[:, 0]), 1e-9), 4.0 / np.maximum(np.abs(d[:, 1]), 1e-9))
    for c, r in zip(rng.uniform(-3.5, 3.5, (12, 2)), rng.uniform(0.15, 0.5, 12)):
        if np.hypot(*c) < r + 0.6:
            continue
        b = d @ c
        disc = b * b - (c @ c - r * r)
        t = b - np.sqrt(np.where(disc >= 0, disc, np.nan))
        ranges = np.fmin(ranges, np.where((disc >= 0) & (t > 0), t, np.inf))
    ranges[rng.random(beams) < 0.03] = np.inf
    return Scan(ranges, -math.pi, 2 * math.pi / beams, 0.05, 8.0, 0.0)


def measure(quick: bool = False) -> list[dict]:
    rng = np.random.default_rng(7)
    cfg = ControllerConfig()
    ctrl = make_controller("idwa", cfg)
    path = [(0.0, 0.0), (2.0, 1.0), (4.0, 3.5), (8.0, 8.0)]
    scans = [cluttered_scan(rng) for _ in range(20)]
    n = 200 if quick else 2000
    samples, ok = [], 0
    for k in range(n + 20):
        v = float(rng.uniform(0.0, cfg.limits.max_speed_mps))
        w = float(rng.uniform(-cfg.limits.max_yaw_rate_rps, cfg.limits.max_yaw_rate_rps))
        inp = Input(0.0,  # one stamp throughout: no recovery can start
                     (0.0, 0.0, float(rng.uniform(-0.5, 1.5))), (v, w), scans[k % len(scans)], None, path)
        t0 = time.perf_counter()
        out = ctrl.step(inp)
        dt = time.perf_counter() - t0
        if k >= 20:  # warm-up
            samples.append(dt)
            ok += out.status == "ok"
    stats = percentiles(samples, scale=1e3)
    cand = cfg.v_samples * cfg.w_samples
    note = f"idwa, {cand} candidates x {cfg.steps} steps, 360 beams, n={stats['n']}, {ok} of them ok"
    return [{"metric": "control step", "median": stats["median"], "p99": stats["p99"], "value": stats["mean"],
             "unit": "ms", "target": f"p99 < {TARGET_P99_MS:g}", "note": note}]


if __name__ == "__main__":
    for row in measure(quick=False):
        print(row)
