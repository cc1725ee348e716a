"""Every obstacle of a scenario as numpy arrays, so that the sim's per-step work does not loop in
Python over obstacles (a 100,000-obstacle world ran at 0.4 % of real time, issue 18 item 10).

    arr = ObstacleArrays(scenario.obstacles)
    xy = arr.positions(t)                    # (N, 2) centers at sim time t, scenario-file order
    d = arr.signed_distance(xy, (x, y))      # (N,) distance from a point to each shape
    close = arr.within(xy, (x, y), 12.0)     # (N,) bool: shapes that may reach within 12 m of the point

`positions` is motion.obstacle_position for all obstacles at once, with the same arithmetic in the
same order (bit-identical: a patrol still walks its segments one by one, vectorised over the
obstacles), and `signed_distance` is geometry.circle_sdf / box_sdf likewise.
"""
from __future__ import annotations

import math

import numpy as np

from wolfnav.world.model import Obstacle
from wolfnav.world.motion import patrol_lengths


class ObstacleArrays:
    """Shapes, motions and reach of obstacles, one row each, in the order given."""

    def __init__(self, obstacles: tuple[Obstacle, ...] | list[Obstacle]):
        obs = list(obstacles)
        n = len(obs)
        self.obstacles = obs
        self.is_circle = np.array([o.kind == "circle" for o in obs], dtype=bool)
        self.center = np.array([o.center for o in obs], dtype=float).reshape(n, 2)
        self.radius = np.array([o.radius_m if o.kind == "circle" else 0.0 for o in obs], dtype=float)
        self.size = np.array([o.size if o.kind == "box" else (0.0, 0.0) for o in obs], dtype=float).reshape(n, 2)
        self.angle = np.array([o.angle_rad if o.kind == "box" else 0.0 for o in obs], dtype=float)
        # reach: the radius of a circle around the center holding the whole shape [m]
        self.reach = np.where(self.is_circle, self.radius, 0.5 * np.hypot(self.size[:, 0], self.size[:, 1]))
        self.moving = np.array([o.moving for o in obs], dtype=bool)
        self._cos, self._sin = np.cos(self.angle), np.sin(self.angle)
        vel = [i for i, o in enumerate(obs) if o.velocity is not None]
        self._vel_idx = np.array(vel, dtype=int)
        self._vel = np.array([obs[i].velocity for i in vel], dtype=float).reshape(-1, 2)
        self._patrol = _Patrols([(i, o) for i, o in enumerate(obs) if o.velocity is None and o.waypoints is not None])

    def __len__(self) -> int:
        return len(self.obstacles)

    def positions(self, t: float) -> np.ndarray:
        """(N, 2) centers at sim time t (CONTRACT §5: static, constant velocity, closed patrol)."""
        xy = self.center.copy()
        if self._vel_idx.size:
            xy[self._vel_idx] = self.center[self._vel_idx] + self._vel * t
        if self._patrol.idx.size:
            xy[self._patrol.idx] = self._patrol.at(t)
        return xy

    def signed_distance(self, xy: np.ndarray, point) -> np.ndarray:
        """(N,) signed distance from `point` to each shape placed at `xy` (negative inside)."""
        dx, dy = point[0] - xy[:, 0], point[1] - xy[:, 1]
        disc = np.hypot(dx, dy) - self.radius  # circle_sdf: hypot(p - c) - r
        # box_sdf: into the box frame, then the usual box distance
        qx = np.abs(self._cos * dx + self._sin * dy) - 0.5 * self.size[:, 0]
        qy = np.abs(-self._sin * dx + self._cos * dy) - 0.5 * self.size[:, 1]
        box = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0)) + np.minimum(np.maximum(qx, qy), 0.0)
        return np.where(self.is_circle, disc, box)

    def within(self, xy: np.ndarray, point, radius_m: float) -> np.ndarray:
        """(N,) bool: which shapes at `xy` may have some part within radius_m of point."""
        d2 = (xy[:, 0] - point[0]) ** 2 + (xy[:, 1] - point[1]) ** 2
        return d2 <= (radius_m + self.reach) ** 2


class _Patrols:
    """The closed-loop patrols, padded to the longest loop so that one segment step is one array op."""

    def __init__(self, rows: list[tuple[int, Obstacle]]):
        self.idx = np.array([i for i, _ in rows], dtype=int)
        k = max((len(o.waypoints) for _, o in rows), default=0)
        n = len(rows)
        self.seg = np.full((n, k), math.nan)  # padding never matches (s < nan is false): left over -> start
        self.a = np.zeros((n, k, 2))
        self.b = np.zeros((n, k, 2))
        self.total = np.zeros(n)
        self.speed = np.zeros(n)
        self.start = np.zeros((n, 2))
        for r, (_, o) in enumerate(rows):
            pts = o.waypoints
            lengths = patrol_lengths(pts)
            m = len(pts)
            self.seg[r, :m] = lengths
            self.a[r, :m] = pts
            self.b[r, :m] = [pts[(i + 1) % m] for i in range(m)]
            self.total[r] = sum(lengths)  # the same float sum as motion._loop
            self.speed[r] = o.speed_mps
            self.start[r] = pts[0]

    def at(self, t: float) -> np.ndarray:
        """motion.obstacle_position of every patrol at t, step for step the same arithmetic."""
        s = np.fmod(self.speed * t, self.total)
        s = np.where(s < 0.0, s + self.total, s)
        out = self.start.copy()  # s == the loop length up to rounding: back at the start
        todo = np.ones(len(s), dtype=bool)
        for i in range(self.seg.shape[1]):
            seg = self.seg[:, i]
            hit = todo & (s < seg)
            if hit.any():
                f = s[hit] / seg[hit]
                a, b = self.a[hit, i], self.b[hit, i]
                out[hit] = a + (b - a) * f[:, None]
            todo &= ~hit
            s = np.where(todo, s - seg, s)
        return out


__all__ = ["ObstacleArrays"]
