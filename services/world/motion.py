"""Motion, exactly as time functions: the robot's unicycle step and moving obstacles (docs/interfaces.md §5).

Pure functions of their arguments; the world calls them every physics step, and anything else
(a planner predicting obstacles, a test) can call them with any t.
"""
from __future__ import annotations

import functools
import math

from wolfnav.world.model import Obstacle


def unicycle_step(x: float, y: float, theta: float, v: float, w: float, dt: float) -> tuple[float, float, float]:
    """Advance a differential drive (formula 21 with vy = 0) by dt with v, w held constant.

    Formula 21 is x' = v cos θ, y' = v sin θ, θ' = ω. For (v, ω) constant over the step its exact
    solution is the arc below; for ω = 0 it is formula 21's straight step to the letter. Integrating
    the arc (instead of the Euler step formula 21 prints for Δt) leaves no error that grows with the
    step: a constant command traces the true circle.
    """
    dth = w * dt
    half = 0.5 * dth
    # sin(d/2)/(d/2), with its series where the division would lose digits.
    sinc = 1.0 - half * half / 6.0 if abs(half) < 1e-4 else math.sin(half) / half
    chord = v * dt * sinc  # straight distance from the start of the arc to its end
    mid = theta + half  # the chord's direction
    return x + chord * math.cos(mid), y + chord * math.sin(mid), theta + dth


def obstacle_position(obstacle: Obstacle, t: float) -> tuple[float, float]:
    """Where `obstacle`'s center is at sim time t (seconds), per docs/interfaces.md §5.

    Static: its center. Constant velocity: center + velocity·t, for ever (walls do not stop it).
    Waypoints: the closed loop w0 → w1 → … → w_last → w0 at `speed`, at w0 at t = 0.
    """
    if obstacle.velocity is not None:
        return obstacle.center[0] + obstacle.velocity[0] * t, obstacle.center[1] + obstacle.velocity[1] * t
    if obstacle.waypoints is None:
        return obstacle.center
    pts = obstacle.waypoints
    lengths, total = _loop(pts)
    s = math.fmod(obstacle.speed_mps * t, total)
    if s < 0.0:
        s += total
    for i, seg in enumerate(lengths):
        if s < seg:
            (ax, ay), (bx, by) = pts[i], pts[(i + 1) % len(pts)]
            f = s / seg
            return ax + (bx - ax) * f, ay + (by - ay) * f
        s -= seg
    return pts[0]  # s == loop length up to rounding: back at the start


def patrol_lengths(waypoints) -> list[float]:
    """Lengths of the closed loop's segments, the last one closing w_last → w0."""
    n = len(waypoints)
    return [math.dist(waypoints[i], waypoints[(i + 1) % n]) for i in range(n)]


@functools.lru_cache(maxsize=256)
def _loop(waypoints: tuple) -> tuple[list[float], float]:
    lengths = patrol_lengths(waypoints)
    return lengths, sum(lengths)
