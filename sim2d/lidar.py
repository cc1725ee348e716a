"""A 2D lidar by analytic, vectorized ray casting (pure: the shapes and the pose are passed in).

Conventions (those of sensor_msgs/LaserScan, so a scan can be published as is):
- ranges in the robot frame: beam i points at angle_min + i·angle_increment from the robot's
  heading, counter-clockwise; angle_min = -fov/2 and angle_increment = fov/beams, so the default
  360 beams over 2π start straight behind (-π) and end one increment short of +π;
- no return within range_max: +inf; a return closer than range_min: -inf (REP 117);
- the rays start at the robot's center and ignore the robot's own disc;
- noise, when asked for, is Gaussian with `noise_std_m`, drawn from the numpy Generator passed in,
  added before the range limits are applied.

Each beam is intersected in closed form with every disc, every (rotated) box and the four bound
walls at once with numpy: a 360-beam scan against 20 obstacles takes a few hundred microseconds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wolfnav.world.robot import Lidar


@dataclass(frozen=True)
class Shapes:
    """Obstacles at one instant, as arrays (world frame, metres, radians)."""

    circle_centers: np.ndarray  # (C, 2)
    circle_radii: np.ndarray  # (C,)
    box_centers: np.ndarray  # (B, 2)
    box_half_sizes: np.ndarray  # (B, 2): half width, half height
    box_angles: np.ndarray  # (B,)

    @staticmethod
    def empty() -> "Shapes":
        return Shapes(np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))


class LidarModel:
    """Beam geometry of a `Lidar` and its scan; see the module docstring for the conventions."""

    def __init__(self, cfg: Lidar):
        self.cfg = cfg
        self.angle_increment_rad = cfg.fov_rad / cfg.beams
        self.angle_min_rad = -0.5 * cfg.fov_rad
        self.angle_max_rad = self.angle_min_rad + (cfg.beams - 1) * self.angle_increment_rad
        self.range_min_m = cfg.range_min_m
        self.range_max_m = cfg.range_max_m
        self.scan_period_s = 1.0 / cfg.rate_hz
        self.angles = self.angle_min_rad + np.arange(cfg.beams) * self.angle_increment_rad
        self._cos = np.cos(self.angles)
        self._sin = np.sin(self.angles)

    def scan(self, pose, shapes: Shapes, bounds=None, rng: np.random.Generator | None = None) -> np.ndarray:
        """Ranges (float64, metres, length `beams`) seen from pose (x, y, θ).

        bounds (xmin, ymin, xmax, ymax): the walls, seen from inside. rng: draws the noise when the
        Lidar's noise_std_m > 0 (required then, so that noise is always seeded by the caller).
        """
        x, y, th = pose
        ct, st = math.cos(th), math.sin(th)
        # World-frame beam directions: the beam angles rotated by the heading.
        dx = ct * self._cos - st * self._sin
        dy = st * self._cos + ct * self._sin
        hit = np.full(dx.shape, np.inf)
        if bounds is not None:
            hit = np.minimum(hit, _walls(x, y, dx, dy, bounds))
        if len(shapes.circle_radii):
            hit = np.minimum(hit, _circles(x, y, dx, dy, shapes.circle_centers, shapes.circle_radii))
        if len(shapes.box_angles):
            hit = np.minimum(hit, _boxes(x, y, dx, dy, shapes.box_centers, shapes.box_half_sizes, shapes.box_angles))
        if self.cfg.noise_std_m > 0.0:
            if rng is None:
                raise ValueError("lidar noise is on: pass a seeded numpy Generator")
            hit = hit + rng.normal(0.0, self.cfg.noise_std_m, hit.shape)
        hit[hit > self.range_max_m] = np.inf
        hit[hit < self.range_min_m] = -np.inf
        return hit


def _walls(x, y, dx, dy, bounds) -> np.ndarray:
    """Distance along each beam to the bound walls, from a point inside them."""
    xmin, ymin, xmax, ymax = bounds
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(dx > 0, (xmax - x) / dx, np.where(dx < 0, (xmin - x) / dx, np.inf))
        ty = np.where(dy > 0, (ymax - y) / dy, np.where(dy < 0, (ymin - y) / dy, np.inf))
    t = np.minimum(tx, ty)
    return np.where(t >= 0.0, t, np.inf)


def _circles(x, y, dx, dy, centers, radii) -> np.ndarray:
    """Nearest intersection of each beam with any disc: |o + t·d - c| = r, t ≥ 0 (|d| = 1)."""
    ox = centers[:, 0:1] - x  # (C, 1): center relative to the ray origin
    oy = centers[:, 1:2] - y
    b = ox * dx + oy * dy  # (C, N): projection of the center on the beam
    c = ox * ox + oy * oy - (radii * radii)[:, None]
    disc = b * b - c
    root = np.sqrt(np.maximum(disc, 0.0))
    near = b - root
    # From inside a disc (only in a collision) the beam sees its far side.
    t = np.where(near >= 0.0, near, b + root)
    t = np.where((disc >= 0.0) & (t >= 0.0), t, np.inf)
    return t.min(axis=0)


def _boxes(x, y, dx, dy, centers, half, angles) -> np.ndarray:
    """Nearest intersection of each beam with any rotated box (slab method in each box's frame)."""
    ca = np.cos(angles)[:, None]
    sa = np.sin(angles)[:, None]
    rx = x - centers[:, 0:1]
    ry = y - centers[:, 1:2]
    # Ray origin and directions in each box's frame (rotation by -angle).
    px = ca * rx + sa * ry  # (B, 1)
    py = -sa * rx + ca * ry
    ux = ca * dx + sa * dy  # (B, N)
    uy = -sa * dx + ca * dy
    hx = half[:, 0:1]
    hy = half[:, 1:2]
    tiny = 1e-300  # a beam parallel to a slab: huge finite times keep the signs right, no 0·inf
    with np.errstate(over="ignore"):
        ix = 1.0 / np.where(ux == 0.0, tiny, ux)
        iy = 1.0 / np.where(uy == 0.0, tiny, uy)
        t1x, t2x = (-hx - px) * ix, (hx - px) * ix
        t1y, t2y = (-hy - py) * iy, (hy - py) * iy
    t_in = np.maximum(np.minimum(t1x, t2x), np.minimum(t1y, t2y))
    t_out = np.minimum(np.maximum(t1x, t2x), np.maximum(t1y, t2y))
    t = np.where(t_in >= 0.0, t_in, t_out)
    t = np.where((t_out >= t_in) & (t >= 0.0), t, np.inf)
    return t.min(axis=0)
