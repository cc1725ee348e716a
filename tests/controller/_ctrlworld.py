"""Tiny analytic worlds for the controller tests: discs and wall segments, a ray-cast lidar,
and a unicycle base that obeys the limits. No simulator, no randomness."""
from __future__ import annotations

import math

import numpy as np

from wolfnav.controller import Input, Scan
from wolfnav.world.robot import RobotLimits

BEAMS = 360
ANGLE_MIN = -math.pi
INC = 2 * math.pi / BEAMS
RANGE_MIN, RANGE_MAX = 0.05, 8.0


class World:
    def __init__(self, discs=(), walls=(), movers=()):
        self.discs = [tuple(map(float, d)) for d in discs]  # (cx, cy, r)
        self.walls = [(np.asarray(a, float), np.asarray(b, float)) for a, b in walls]
        self.movers = [tuple(map(float, d)) for d in movers]  # (cx, cy, r, vx, vy) at t = 0, constant velocity

    def at(self, t: float) -> "World":
        """The world at time t: every mover a static disc where it is then."""
        if not self.movers:
            return self
        return World(self.discs + [(cx + vx * t, cy + vy * t, r) for cx, cy, r, vx, vy in self.movers], self.walls)

    def ranges(self, pose) -> np.ndarray:
        x, y, th = pose
        ang = th + ANGLE_MIN + INC * np.arange(BEAMS)
        dx, dy = np.cos(ang), np.sin(ang)
        best = np.full(BEAMS, np.inf)
        for cx, cy, r in self.discs:
            ox, oy = x - cx, y - cy
            b = ox * dx + oy * dy
            disc = b * b - (ox * ox + oy * oy - r * r)
            t = -b - np.sqrt(np.where(disc >= 0, disc, np.nan))
            best = np.fmin(best, np.where((disc >= 0) & (t > 0), t, np.inf))
        for a, c in self.walls:
            e = c - a
            den = dx * (-e[1]) + dy * e[0]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = ((a[0] - x) * (-e[1]) + (a[1] - y) * e[0]) / den
                s = (dx * (a[1] - y) - dy * (a[0] - x)) / den
            best = np.fmin(best, np.where((t > 0) & (s >= 0) & (s <= 1), t, np.inf))
        best[(best < RANGE_MIN) | (best > RANGE_MAX)] = np.inf
        return best

    def scan(self, pose, stamp_s: float) -> Scan:
        return Scan(self.ranges(pose), ANGLE_MIN, INC, RANGE_MIN, RANGE_MAX, stamp_s)

    def clearance(self, xy, radius: float) -> np.ndarray:
        """Exact surface clearance of a disc robot at points (..., 2)."""
        xy = np.asarray(xy, float)
        d = np.full(xy.shape[:-1], np.inf)
        for cx, cy, r in self.discs:
            d = np.minimum(d, np.hypot(xy[..., 0] - cx, xy[..., 1] - cy) - r)
        for a, c in self.walls:
            e = c - a
            t = np.clip(((xy - a) @ e) / (e @ e), 0, 1)
            d = np.minimum(d, np.linalg.norm(xy - (a + t[..., None] * e), axis=-1))
        return d - radius


def step_base(pose, vel, cmd, lim: RobotLimits, dt: float):
    """The base: the command reached within the acceleration / braking limits, exact unicycle arc."""
    def toward(cur, want, up, down):
        rate = up if abs(want) > abs(cur) and want * cur >= 0 else down
        return cur + float(np.clip(want - cur, -rate * dt, rate * dt))
    v = toward(vel[0], cmd[0], lim.max_accel_mps2, lim.max_decel_mps2)
    w = toward(vel[1], cmd[1], lim.max_yaw_accel_rps2, lim.max_yaw_decel_rps2)
    x, y, th = pose
    if abs(w) < 1e-9:
        x, y = x + v * math.cos(th) * dt, y + v * math.sin(th) * dt
    else:
        x += v / w * (math.sin(th + w * dt) - math.sin(th))
        y -= v / w * (math.cos(th + w * dt) - math.cos(th))
    return (x, y, th + w * dt), (v, w)


def simulate(ctrl, world: World, start, goal, path=None, seconds=20.0, vel=(0.0, 0.0), replan=None):
    """Closed loop at the control period; returns (poses, outputs); pose k is at time k·dt (movers).

    replan(pose, n): the planner's answer to the n-th replan request (n = 1, 2, ...), made from the
    pose of the request; the next step has it as its path (None: the path stays)."""
    lim, dt = ctrl.config.limits, ctrl.config.control_period_s
    pose, poses, outs, asked = tuple(map(float, start)), [], [], 0
    for k in range(int(round(seconds / dt))):
        t = k * dt
        out = ctrl.step(Input(t, pose, vel, world.at(t).scan(pose, t), goal, path))
        poses.append(pose)
        outs.append(out)
        if out.status == "goal_reached":
            break
        if replan is not None and out.replan_requested:
            asked += 1
            path = replan(pose, asked) or path
        pose, vel = step_base(pose, vel, (out.v, out.w), lim, dt)
    poses.append(pose)
    return np.asarray(poses), outs
