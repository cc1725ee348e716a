"""A scenario's static obstacles as an occupancy Grid (what the map server publishes on `map`).

A cell is occupied (100) when its center lies inside a static disc or (rotated) box; every other
cell is free (0), except a one-cell border on all four sides: the scenario's bounds are walls.
The grid covers the bounds exactly (rounded up to whole cells), origin at (xmin, ymin).
Moving obstacles are left out: they are the local controller's business, not the map's.
"""
from __future__ import annotations

import math

import numpy as np

from wolfnav.errors import InputError
from wolfnav.mapgrid import Grid
from wolfnav.schemas.limits import MAX_GRID_CELLS  # the bus's bound: a map it would drop is not made
from wolfnav.world.model import Obstacle, Scenario

OCCUPIED = 100
FREE = 0
# MAX_GRID_CELLS: 5000 x 5000 is 250 m x 250 m at 0.05 m. The planner keeps several float64
# layers of this size (costs, distances), so 25 M cells already take about 1 GB.


def obstacle_mask(obstacle: Obstacle, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Boolean (len(ys), len(xs)): which cell centers (xs, ys the centers) lie inside the obstacle."""
    cx, cy = obstacle.center
    dx = xs[None, :] - cx
    dy = ys[:, None] - cy
    if obstacle.kind == "circle":
        return dx * dx + dy * dy <= obstacle.radius_m ** 2
    if obstacle.kind == "box":
        c, s = math.cos(obstacle.angle_rad), math.sin(obstacle.angle_rad)
        u = dx * c + dy * s  # the box's own frame: rotate by -angle
        v = -dx * s + dy * c
        w, h = obstacle.size
        return (np.abs(u) <= 0.5 * w) & (np.abs(v) <= 0.5 * h)
    raise InputError(f"unknown obstacle type {obstacle.kind!r}", field=f"obstacle[{obstacle.index}].type")


def rasterize(scenario: Scenario, resolution_m: float = 0.05) -> Grid:
    """Grid of the scenario's static obstacles over its bounds, walls at the bounds occupied."""
    if not resolution_m > 0:
        raise InputError(f"resolution must be > 0 m, got {resolution_m}", field="resolution")
    xmin, ymin, xmax, ymax = scenario.bounds
    width = int(math.ceil((xmax - xmin) / resolution_m - 1e-9))
    height = int(math.ceil((ymax - ymin) / resolution_m - 1e-9))
    if width < 3 or height < 3:
        raise InputError(f"bounds {scenario.bounds} give a {width} x {height} grid at {resolution_m} m",
                         source=scenario.source, field="world.bounds")
    if width * height > MAX_GRID_CELLS:  # checked before allocating: ±1e6 m bounds asked for 1.4 PiB
        raise InputError(f"bounds {scenario.bounds} give a {width} x {height} grid at {resolution_m:g} m, "
                         f"more than the {MAX_GRID_CELLS:,} cells a map may have (250 m x 250 m at 0.05 m); "
                         f"use smaller bounds or a coarser resolution", source=scenario.source, field="world.bounds")
    data = np.full((height, width), FREE, dtype=np.int8)
    xs = xmin + (np.arange(width) + 0.5) * resolution_m
    ys = ymin + (np.arange(height) + 0.5) * resolution_m
    for ob in scenario.static_obstacles:
        # only the window around the obstacle: its bounding circle
        reach = ob.radius_m if ob.kind == "circle" else 0.5 * math.hypot(*ob.size)
        c0, c1 = np.searchsorted(xs, [ob.center[0] - reach, ob.center[0] + reach])
        r0, r1 = np.searchsorted(ys, [ob.center[1] - reach, ob.center[1] + reach])
        if c0 >= c1 or r0 >= r1:
            continue
        mask = obstacle_mask(ob, xs[c0:c1], ys[r0:r1])
        data[r0:r1, c0:c1][mask] = OCCUPIED
    data[0, :] = data[-1, :] = OCCUPIED
    data[:, 0] = data[:, -1] = OCCUPIED
    return Grid(data=data, resolution_m=float(resolution_m), origin=(float(xmin), float(ymin)))
