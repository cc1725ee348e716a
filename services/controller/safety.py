"""Braking admissibility (ours, beyond the paper; `ControllerConfig(braking_admissibility=True)`).

A candidate (v, ω) is admissible only if the robot, holding it for one control period and then
braking at the base's limit vb along its arc, comes to a halt

- before any static lidar point: the stopping distance v·Δt + v²/(2·vb) fits into the free arc
  length (the arc before the first pose within the contact margin), which is (24) read as in
  Fox et al. (`window.admissible`), checked here on its own so that the rule stands in one place;
- and outside the swept area of every tracked mover: at each time τ of the braking path (and for
  `stop_wait_s` after the halt) the robot's pose must keep the contact margin off the capsule the
  mover sweeps over [τ, τ + sweep_ahead_s] at its tracked velocity, the capsule's radius grown with
  time by the fixed growth plus k·σ_v of the track's fitted velocity (the tracker's uncertainty).
  A time-to-collision test: nothing the controller knows can reach the robot within sweep_ahead_s
  of any moment of its braking path.

"Nearer than now" stays lenient (a pose no nearer to the capsule than the current one is no
contact), so a robot already inside a margin may still turn or drive out of it.
When no candidate passes, the controller brakes at the limit along its current arc: the braking
path the last step found admissible. It never drives on. Once halted (v ≤ vb·Δt) inside a mover's
swept area it backs off along the safest direction: of the pairs free of static points, the one
whose braking path keeps furthest off the capsules (Table 4 has v_min = 0, so forward or turning,
at the speeds the window allows from a halt).
"""
from __future__ import annotations

import numpy as np

from wolfnav.controller import window
from wolfnav.controller.tracking import MovingObstacle, in_robot_frame


def stopping_distance(v: np.ndarray, dt: float, decel_mps2: float) -> np.ndarray:
    """Arc length (N,) to a halt: one period held at v, then braking at decel_mps2."""
    vv = np.maximum(np.asarray(v, dtype=float), 0.0)
    return vv * dt + vv * vv / (2.0 * decel_mps2)


def can_stop(free_m: np.ndarray, v: np.ndarray, dt: float, decel_mps2: float) -> np.ndarray:
    """(N,) bool: the stopping distance fits into the free arc length (+inf: nothing ahead)."""
    return stopping_distance(v, dt, decel_mps2) <= np.asarray(free_m, dtype=float) + 1e-9


def swept_clearance(xy: np.ndarray, tau_s: np.ndarray, moving: list[MovingObstacle], pose,
                    ahead_s: float, growth_mps: float, sigma_k: float) -> np.ndarray:
    """Surface distance (N, K + 1) from robot-frame positions xy (N, K + 1, 2) at times tau_s to the
    capsule each mover sweeps over [τ, τ + ahead_s]: the segment from center + v·τ to
    center + v·(τ + ahead_s), radius r + (growth_mps + sigma_k·σ_v)·(τ + ahead_s). +inf without
    movers. All candidates and times at once, one mover at a time."""
    out = np.full(xy.shape[:-1], np.inf)
    if not moving:
        return out
    px, py = xy[..., 0], xy[..., 1]
    for m in moving:
        cx, cy, vx, vy = in_robot_frame(m, pose)
        ax, ay = cx + vx * tau_s, cy + vy * tau_s  # (K + 1,) the capsule's start at each time
        dx, dy = vx * ahead_s, vy * ahead_s  # its axis, the same at every time
        len2 = dx * dx + dy * dy
        rx, ry = px - ax, py - ay
        u = np.clip((rx * dx + ry * dy) / len2, 0.0, 1.0) if len2 > 0 else np.zeros_like(rx)
        d = np.hypot(rx - u * dx, ry - u * dy)
        grow = (growth_mps + sigma_k * m.speed_sigma_mps) * (tau_s + ahead_s)
        np.minimum(out, d - (m.radius_m + grow), out=out)
    return out


def mover_admissible(local: np.ndarray, v: np.ndarray, dt: float, decel_mps2: float, extra_s: float,
                     moving: list[MovingObstacle], pose, robot_radius_m: float, margin_m: float,
                     ahead_s: float, growth_mps: float, sigma_k: float, buffer_m: float = 0.0):
    """(N,) bool: the candidate's braking path (and its halt for extra_s) keeps margin_m off the
    swept capsule of every mover, or at least gets no nearer to it than the robot is now; the same
    with margin_m + buffer_m; and (N,) the least clearance to the capsules along that path (+inf
    without movers)."""
    if not moving:
        ones = np.ones(v.shape[0], dtype=bool)
        return ones, ones, np.full(v.shape[0], np.inf)
    xy, tau = window.braking_path(local, v, dt, decel_mps2, extra_s)
    d = swept_clearance(xy, tau, moving, pose, ahead_s, growth_mps, sigma_k) - robot_radius_m
    later, now = d[:, 1:], d[:, :1]
    nearer = later < now - 1e-9
    ok = ~((later <= margin_m) & nearer).any(axis=1)
    roomy = ~((later <= margin_m + buffer_m) & nearer).any(axis=1)
    return ok, roomy, later.min(axis=1)
