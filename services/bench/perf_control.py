"""`wolfnav bench perf --only control`: one IDWA control step, 360 beams, cluttered scan, default sampling.

Three rows: the paper's IDWA (predict_motion off), ours with the tracker on, and that with the opt-in
braking admissibility, in the same room with
three discs moving at 0.3 to 0.5 m/s, so that every step tracks clusters and predicts moving
obstacles along the rollouts (stamps advance by the scan period; recovery kept out of the timing)."""
from __future__ import annotations

import math
import time

import numpy as np

from wolfnav.bench.report import percentiles
from wolfnav.controller import ControllerConfig, Input, Scan, make_controller

TARGET_P99_MS = 5.0


def room_scan(pose, t: float, discs: np.ndarray, movers: np.ndarray, beams: int = 360) -> Scan:
    """A room 8 m across round the origin with static discs (x, y, r) and movers (x, y, r, vx, vy,
    period s: each goes to and fro along its velocity, a sine), ray-cast from pose at time t."""
    x, y, th = pose
    ang = th - math.pi + 2 * math.pi / beams * np.arange(beams)
    d = np.stack((np.cos(ang), np.sin(ang)), axis=1)
    with np.errstate(divide="ignore"):
        tx = np.where(d[:, 0] > 0, (4.0 - x) / d[:, 0], (-4.0 - x) / d[:, 0])
        ty = np.where(d[:, 1] > 0, (4.0 - y) / d[:, 1], (-4.0 - y) / d[:, 1])
    ranges = np.minimum(tx, ty)
    now = [(cx, cy, r) for cx, cy, r in discs]
    for cx, cy, r, vx, vy, period in movers:
        a = period / (2 * math.pi) * math.sin(2 * math.pi * t / period)  # velocity (vx, vy) at t = 0
        now.append((cx + vx * a, cy + vy * a, r))
    for cx, cy, r in now:
        c = np.array([cx - x, cy - y])
        b = d @ c
        disc = b * b - (c @ c - r * r)
        hit = b - np.sqrt(np.where(disc >= 0, disc, np.nan))
        ranges = np.fmin(ranges, np.where((disc >= 0) & (hit > 0), hit, np.inf))
    return Scan(ranges, -math.pi, 2 * math.pi / beams, 0.05, 8.0, t)


def room(rng: np.random.Generator) -> tuple[list, list]:
    """The bench's global path and static discs (x, y, r), none within 0.6 m of the robot at the origin."""
    path = [(0.0, 0.0), (2.0, 1.0), (4.0, 3.5), (8.0, 8.0)]
    discs = [(cx, cy, r) for (cx, cy), r in zip(rng.uniform(-3.5, 3.5, (12, 2)), rng.uniform(0.15, 0.5, 12))
             if math.hypot(cx, cy) > r + 0.6]
    return path, discs


def timed_steps(ctrl, rng: np.random.Generator, path, discs, movers: np.ndarray, n: int, beams: int = 360,
                warmup: int = 20):
    """(wall seconds, Output) of n control steps after `warmup` untimed ones: the robot at the origin,
    a random (v, ω) within the limits and a drifting heading each step, stamps 0.1 s apart, the
    recovery kept out (the robot stays put)."""
    lim = ctrl.config.limits
    th = 0.0
    for k in range(n + warmup):
        v = float(rng.uniform(0.0, lim.max_speed_mps))
        w = float(rng.uniform(-lim.max_yaw_rate_rps, lim.max_yaw_rate_rps))
        th += 0.1 * float(rng.uniform(-0.5, 0.5))
        t = 0.1 * k
        inp = Input(t, (0.0, 0.0, th), (v, w), room_scan((0.0, 0.0, th), t, discs, movers, beams), None, path)
        ctrl.progress.reset()  # the robot stays put: no recovery may start
        t0 = time.perf_counter()
        out = ctrl.step(inp)
        dt = time.perf_counter() - t0
        if k >= warmup:
            yield dt, out


def measure(quick: bool = False) -> list[dict]:
    rows = []
    for predict, safe in ((False, False), (True, False), (True, True)):
        rng = np.random.default_rng(7)
        cfg = ControllerConfig(predict_motion=predict, braking_admissibility=safe)
        ctrl = make_controller("idwa", cfg)
        path, discs = room(rng)
        movers = np.array([(2.0, -1.0, 0.3, 0.0, 0.4, 12.0), (-1.5, 2.0, 0.25, 0.5, 0.0, 10.0),
                           (1.0, 2.5, 0.3, -0.3, -0.3, 14.0)])
        n = 200 if quick else 2000
        samples, ok, with_tracks = [], 0, 0
        for dt, out in timed_steps(ctrl, rng, path, discs, movers, n):
            samples.append(dt)
            ok += out.status == "ok"
            with_tracks += bool(out.moving)
        stats = percentiles(samples, scale=1e3)
        cand = cfg.v_samples * cfg.w_samples
        what = ("idwa + motion prediction" + (" + braking admissibility" if safe else "") if predict
                else "idwa (paper, no prediction)")
        note = (f"{what}, {cand} candidates x {cfg.steps} steps, 360 beams, n={stats['n']}, {ok} of them ok, "
                f"{with_tracks} with moving tracks")
        label = " (tracking, braking admissibility)" if safe else " (tracking)" if predict else ""
        rows.append({"metric": "control step" + label, "median": stats["median"],
                     "p99": stats["p99"], "value": stats["mean"], "unit": "ms", "target": f"p99 < {TARGET_P99_MS:g}",
                     "note": note})
    return rows


if __name__ == "__main__":
    for row in measure(quick=False):
        print(row)
