"""A scenario's static obstacles as an occupancy Grid (what the map server publishes on `map`).

A cell is occupied (100) when a static (rotated) box covers any part of it (more than its edge), or
when its center lies inside a static disc; every other cell is free (0), except a one-cell border
on all four sides: the scenario's bounds are walls.
Boxes: covering every cell a box touches makes the map a superset of it, so a path that keeps the
radius from the occupied cells keeps it from the box. The center rule left up to half a cell of a
box's side (and half a diagonal of a corner) outside its cells, and plans on the map passed up to
1.7 cm inside boxes, axis-aligned ones too (bench planning, 5 of 200 generated worlds).
Discs keep the center rule, a measured choice rather than a guarantee: the distance field (to cell
edges, `planner.pathcost.clearance_field`) may then overstate the clearance to a disc by up to half
a cell (2.5 cm at 0.05 m), but a path only touches a disc's rim at a point and no plan over 450
worlds passed inside one (bench planning), while covering the rims too narrowed paper-s1's gaps by
a cell: the paper's planners at r + 0.1 m then found a plan at 20 to 23 of Table 5's 50 seeds
instead of 50.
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


def obstacle_mask(obstacle: Obstacle, xs: np.ndarray, ys: np.ndarray, half_cell_m: float = 0.0) -> np.ndarray:
    """Boolean (len(ys), len(xs)): which cells (xs, ys their centers, half_cell_m half their side)
    the obstacle overlaps by more than their edge; half_cell_m = 0: which centers lie inside it.
    A disc (any half_cell_m): the cell's center is inside it (module docstring). A box: no separating
    axis among the box's two and the grid's two (the separating-axis test of two rectangles)."""
    cx, cy = obstacle.center
    dx = xs[None, :] - cx
    dy = ys[:, None] - cy
    h = float(half_cell_m)
    tol = 1e-9 if h > 0 else -1e-12  # touching along an edge is not overlapping (a door's jamb on a cell line)
    if obstacle.kind == "circle":
        return dx * dx + dy * dy <= obstacle.radius_m ** 2
    if obstacle.kind == "box":
        c, s = math.cos(obstacle.angle_rad), math.sin(obstacle.angle_rad)
        u = dx * c + dy * s  # the box's own frame: rotate by -angle
        v = -dx * s + dy * c
        w, hh = 0.5 * obstacle.size[0], 0.5 * obstacle.size[1]
        reach = h * (abs(c) + abs(s))  # the cell's half-extent along either box axis
        inside = (np.abs(u) < w + reach - tol) & (np.abs(v) < hh + reach - tol)
        if h > 0:  # and along the grid's axes: the box's half-extents there
            inside &= (np.abs(dx) < h + w * abs(c) + hh * abs(s) - tol) & (np.abs(dy) < h + w * abs(s) + hh * abs(c) - tol)
        return inside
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
        reach = (ob.radius_m if ob.kind == "circle" else 0.5 * math.hypot(*ob.size)) + resolution_m
        c0, c1 = np.searchsorted(xs, [ob.center[0] - reach, ob.center[0] + reach])
        r0, r1 = np.searchsorted(ys, [ob.center[1] - reach, ob.center[1] + reach])
        if c0 >= c1 or r0 >= r1:
            continue
        mask = obstacle_mask(ob, xs[c0:c1], ys[r0:r1], 0.5 * resolution_m)
        data[r0:r1, c0:c1][mask] = OCCUPIED
    data[0, :] = data[-1, :] = OCCUPIED
    data[:, 0] = data[:, -1] = OCCUPIED
    return Grid(data=data, resolution_m=float(resolution_m), origin=(float(xmin), float(ymin)))
