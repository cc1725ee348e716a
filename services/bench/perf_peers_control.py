"""Perf part `peers_control`: wolfnav's IDWA step beside the C DWA of `dynamic-window-approach`,
on the same scans in the same process, per evaluated trajectory-step.

Both get the same inputs as the `control` part: perf_control.room_scan's cluttered room, 360 beams,
random current (v, ω) and heading per step. The C DWA (its `planning`) takes the scan as a world-frame
point cloud, the robot as the square [-r, r]², the same Δt, horizon and limits, and its window
resolutions are set per step so that it samples the same 20 x 21 = 420 pairs as wolfnav's. It rolls
each pair out step by step and checks every point at every step, leaving a pair at its first
collision; those evaluated steps are counted outside the timing (the same rollout in numpy), so the
per trajectory-step figure is its wall time over what it really evaluated. wolfnav's is its whole
step (critics, fusion, windows) over 420 x 30.
"""
from __future__ import annotations

import time

import numpy as np

from wolfnav.bench import peers
from wolfnav.bench.perf_control import room, room_scan
from wolfnav.bench.report import percentiles


def c_window(dwa, cfg, v: float, w: float, radius: float):
    """A dwa.Config whose window (the C code's, in float32) holds cfg.v_samples x cfg.w_samples pairs."""
    lim, dt = cfg.limits, np.float32(cfg.control_period_s)
    f = np.float32
    min_v = max(f(lim.min_speed_mps), f(v) - f(lim.max_accel_mps2) * dt)
    max_v = min(f(lim.max_speed_mps), f(v) + f(lim.max_accel_mps2) * dt)
    min_w = max(f(-lim.max_yaw_rate_rps), f(w) - f(lim.max_yaw_accel_rps2) * dt)
    max_w = max(f(lim.max_yaw_rate_rps), f(w) + f(lim.max_yaw_accel_rps2) * dt)  # sic: the C code's max
    # n + 0.5 steps across: the C code truncates (max - min) / resolution to n
    res_v = max(float(max_v - min_v), 1e-6) / (cfg.v_samples + 0.5)
    res_w = float(max_w - min_w) / (cfg.w_samples + 0.5)
    return dwa.Config(lim.max_speed_mps, lim.min_speed_mps, lim.max_yaw_rate_rps, lim.max_accel_mps2,
                      lim.max_yaw_accel_rps2, res_v, res_w, cfg.control_period_s, cfg.horizon_s,
                      cfg.heading_weight, cfg.clearance_weight, cfg.speed_weight, [-radius, -radius, radius, radius])


def c_steps(dt: float, horizon: float) -> int:
    """Rollout steps of the C loop `while (time < predictTime) time += dt` in float32."""
    t, n = np.float32(0.0), 0
    while t < np.float32(horizon):
        t, n = np.float32(t + np.float32(dt)), n + 1
    return n


def evaluated_steps(pose, vs, ws, points: np.ndarray, dt: float, steps: int, radius: float) -> int:
    """Trajectory-steps the C DWA evaluates: each pair up to and including its first colliding step."""
    v, w = np.meshgrid(np.asarray(vs, float), np.asarray(ws, float), indexing="ij")
    v, w = v.ravel(), w.ravel()
    x, y, yaw = np.full(v.size, pose[0]), np.full(v.size, pose[1]), np.full(v.size, pose[2])
    alive, total = np.ones(v.size, dtype=bool), 0
    for _ in range(steps):
        yaw = yaw + w * dt
        x, y = x + v * np.cos(yaw) * dt, y + v * np.sin(yaw) * dt
        k = np.flatnonzero(alive)  # a stopped pair is not rolled out further
        total += k.size
        dx, dy = points[None, :, 0] - x[k, None], points[None, :, 1] - y[k, None]
        c, s = np.cos(yaw[k])[:, None], np.sin(yaw[k])[:, None]
        alive[k] = ~((np.abs(dx * c + dy * s) <= radius) & (np.abs(dy * c - dx * s) <= radius)).any(axis=1)
    return total


def measure(quick: bool = False) -> list[dict]:
    from wolfnav.controller import ControllerConfig, Input, make_controller

    dwa, why = peers.load("dynamic-window-approach")
    if dwa is None:
        return [peers.skipped("dynamic-window-approach", why)]
    rng = np.random.default_rng(7)
    cfg = ControllerConfig(predict_motion=False)
    ctrl = make_controller("idwa", cfg)
    path, discs = room(rng)  # the `control` part's room, without its movers
    movers = np.zeros((0, 6))
    radius, steps = cfg.robot_radius_m, c_steps(cfg.control_period_s, cfg.horizon_s)
    n = 30 if quick else 200
    ours, theirs, ours_per, theirs_per, pairs = [], [], [], [], 0
    th = 0.0
    for k in range(n + 5):
        v = float(rng.uniform(0.0, cfg.limits.max_speed_mps))
        w = float(rng.uniform(-cfg.limits.max_yaw_rate_rps, cfg.limits.max_yaw_rate_rps))
        th += 0.1 * float(rng.uniform(-0.5, 0.5))
        scan = room_scan((0.0, 0.0, th), 0.1 * k, discs, movers)
        ok = np.isfinite(scan.ranges) & (scan.ranges < scan.range_max)
        ang = th + scan.angle_min + scan.angle_increment * np.flatnonzero(ok)
        cloud = np.stack([scan.ranges[ok] * np.cos(ang), scan.ranges[ok] * np.sin(ang)], 1).astype(np.float32)
        c_cfg = c_window(dwa, cfg, v, w, radius)
        window = dwa.DynamicWindow((v, w), c_cfg)
        inp = Input(0.1 * k, (0.0, 0.0, th), (v, w), scan, None, path)
        ctrl.progress.reset()  # the robot stays put: no recovery may start
        t0 = time.perf_counter()
        ctrl.step(inp)
        t1 = time.perf_counter()
        dwa.planning((0.0, 0.0, th), (v, w), path[-1], cloud, c_cfg)
        t2 = time.perf_counter()
        if k < 5:  # warm-up
            continue
        done = evaluated_steps((0.0, 0.0, th), window.possible_v, window.possible_w, cloud, cfg.control_period_s, steps, radius)
        pairs += len(window.possible_v) * len(window.possible_w)
        ours.append(t1 - t0)
        theirs.append(t2 - t1)
        ours_per.append((t1 - t0) / (cfg.v_samples * cfg.w_samples * cfg.steps))
        theirs_per.append((t2 - t1) / max(done, 1))
    po, pt = percentiles(ours, 1e3), percentiles(theirs, 1e3)
    so, st = percentiles(ours_per, 1e9), percentiles(theirs_per, 1e9)
    note = f"n={po['n']}, 360 beams, {cfg.v_samples}x{cfg.w_samples} pairs x {cfg.steps} steps"
    return [
        {"metric": "wolfnav idwa step (paper, no prediction)", "median": po["median"], "p99": po["p99"], "unit": "ms",
         "target": "", "note": note},
        {"metric": "peer C DWA step (dynamic-window-approach)", "median": pt["median"], "p99": pt["p99"], "unit": "ms",
         "target": "", "note": f"{note} (C: {pairs / pt['n']:.0f} pairs per step, {steps} steps, stops a pair at its first collision)"},
        {"metric": "per trajectory-step: wolfnav idwa", "median": so["median"], "p99": so["p99"], "unit": "ns", "target": "",
         "note": "whole step / (420 x 30)"},
        {"metric": "per trajectory-step: C DWA", "median": st["median"], "p99": st["p99"], "unit": "ns", "target": "",
         "note": "its step / the trajectory-steps it evaluated"},
        {"metric": "per trajectory-step: C DWA / wolfnav", "value": round(st["median"] / so["median"], 2), "unit": "x",
         "target": ">= 10", "note": "ratio of the medians; > 1: wolfnav is faster"},
    ]
