"""Is there a path for the robot, and how long is the shortest one? For worlds of hundreds of obstacles.

    length_m, points = shortest_length(scenario)     # inf, (0, 2) when start and goal are cut off

The visibility graph of wolfnav.bench.shortest is exact but quadratic in its nodes (about 180 per
disc): fine for ten obstacles, hours for BARN's 240 cylinders. So here:
1. a grid of cell `h` marks a cell free when the robot's disc there keeps at least `h` from every
   static obstacle's exact shape and from the walls. With that margin every segment between two
   8-neighbouring free cells (at most h·√2 long) keeps more than the robot radius: a grid path is a
   real path, never a leak through a gap the robot does not fit.
2. Dijkstra over the 8-connected free cells (scipy.sparse.csgraph) gives a path, or none.
3. String pulling: from each point, jump to the farthest later point whose straight segment keeps
   the radius from every obstacle, checked exactly with the visibility graph's `segment_clearance` (one
   place for the geometry). The result is a path checked exactly; its length is an upper bound on
   the true shortest, a few percent above it at most (the grid's homotopy, pulled taut).
A gap narrower than 2 (r + h) is seen as closed, so `h` is small (2.5 cm, up to 10 cm on 60 m maps).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from wolfnav.bench.shortest import segment_clearance
from wolfnav.world.geometry import obstacle_sdf

_TOL = 1e-9


def grid_step(bounds) -> float:
    """Cell size [m]: 2.5 cm up to 24 m maps, then coarser (10 cm at 60 m: 360 000 cells)."""
    span = max(bounds[2] - bounds[0], bounds[3] - bounds[1])
    return float(min(0.1, max(0.025, span / 600.0)))


def _free_grid(obstacles, bounds, radius_m: float, h: float):
    xmin, ymin, xmax, ymax = bounds
    nx, ny = int(math.floor((xmax - xmin) / h)), int(math.floor((ymax - ymin) / h))
    xs = xmin + (np.arange(nx) + 0.5) * h
    ys = ymin + (np.arange(ny) + 0.5) * h
    need = radius_m + h
    free = np.ones((ny, nx), dtype=bool)
    free[:, (xs < xmin + need) | (xs > xmax - need)] = False
    free[(ys < ymin + need) | (ys > ymax - need), :] = False
    for ob in obstacles:
        reach = need + (ob.radius_m if ob.kind == "circle" else 0.5 * math.hypot(*ob.size))
        i0, i1 = np.searchsorted(xs, ob.center[0] - reach), np.searchsorted(xs, ob.center[0] + reach)
        j0, j1 = np.searchsorted(ys, ob.center[1] - reach), np.searchsorted(ys, ob.center[1] + reach)
        if i0 >= i1 or j0 >= j1:
            continue
        px, py = np.meshgrid(xs[i0:i1], ys[j0:j1])
        free[j0:j1, i0:i1] &= obstacle_sdf(ob, np.stack([px, py], axis=-1)) >= need  # the sim's geometry
    return free, xs, ys


def _nearest_free(free: np.ndarray, xs, ys, p, h: float) -> int | None:
    """The free cell nearest to p whose centre the robot reaches straight from p (within 2 cells)."""
    ny, nx = free.shape
    i, j = int((p[0] - xs[0]) / h + 0.5), int((p[1] - ys[0]) / h + 0.5)
    best, best_d = None, math.inf
    for dj in range(-2, 3):
        for di in range(-2, 3):
            a, b = i + di, j + dj
            if 0 <= a < nx and 0 <= b < ny and free[b, a]:
                d = math.hypot(xs[a] - p[0], ys[b] - p[1])
                if d < best_d:
                    best, best_d = b * nx + a, d
    return best


def _shift(d: int, n: int) -> tuple[slice, slice]:
    """Index ranges of the cells k and k + d that both lie in 0..n-1."""
    return (slice(0, n - d), slice(d, n)) if d >= 0 else (slice(-d, n), slice(0, n + d))


def _grid_path(free: np.ndarray, start_cell: int, goal_cell: int, h: float) -> list[int] | None:
    ny, nx = free.shape
    idx = np.arange(nx * ny).reshape(ny, nx)
    rows, cols, w = [], [], []
    for dj, di, cost in ((0, 1, h), (1, 0, h), (1, 1, h * math.sqrt(2)), (1, -1, h * math.sqrt(2))):
        (sj, tj), (si, ti) = _shift(dj, ny), _shift(di, nx)
        both = free[sj, si] & free[tj, ti]
        rows.append(idx[sj, si][both])
        cols.append(idx[tj, ti][both])
        w.append(np.full(int(both.sum()), cost))
    graph = coo_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(nx * ny, nx * ny)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=start_cell, return_predecessors=True)
    if not np.isfinite(dist[goal_cell]):
        return None
    path = [goal_cell]
    while path[-1] != start_cell:
        path.append(int(pred[path[-1]]))
    return path[::-1]


def segments_clear(a: np.ndarray, b: np.ndarray, obstacles, bounds, radius_m: float) -> np.ndarray:
    """For each segment a[k] -> b[k]: does the robot's disc along it keep clear of everything (exact)?"""
    xmin, ymin, xmax, ymax = bounds
    ok = np.ones(len(a), dtype=bool)
    for p in (a, b):  # the free box is convex: both ends inside it is enough
        ok &= ((p[:, 0] >= xmin + radius_m - _TOL) & (p[:, 0] <= xmax - radius_m + _TOL)
               & (p[:, 1] >= ymin + radius_m - _TOL) & (p[:, 1] <= ymax - radius_m + _TOL))
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    for ob in obstacles:
        reach = radius_m + (ob.radius_m if ob.kind == "circle" else 0.5 * math.hypot(*ob.size))
        near = ok & (lo[:, 0] <= ob.center[0] + reach) & (hi[:, 0] >= ob.center[0] - reach) \
            & (lo[:, 1] <= ob.center[1] + reach) & (hi[:, 1] >= ob.center[1] - reach)
        k = np.flatnonzero(near)
        if k.size:
            ok[k] = segment_clearance(a[k], b[k], ob) >= radius_m - _TOL
    return ok


def _pull(points: np.ndarray, obstacles, bounds, radius_m: float) -> np.ndarray | None:
    """The taut version of a path: from each kept point, the farthest later point in plain sight."""
    out, i = [0], 0
    while i < len(points) - 1:
        later = np.arange(i + 1, len(points))
        ok = segments_clear(np.repeat(points[i:i + 1], len(later), axis=0), points[later], obstacles, bounds, radius_m)
        if not ok.any():
            return None
        i = int(later[np.flatnonzero(ok)[-1]])
        out.append(i)
    return points[out]


def shortest_length(scenario, h: float | None = None) -> tuple[float, np.ndarray]:
    """(length [m], points (M, 2)) of an exactly checked path start -> goal for the robot's disc
    among the static obstacles; (inf, empty) when the grid finds none. See the module docstring."""
    r = scenario.robot
    obstacles = [o for o in scenario.obstacles if not o.moving]
    h = grid_step(scenario.bounds) if h is None else h
    start, goal = np.asarray(r.start, float), np.asarray(r.goal, float)
    if segments_clear(start[None], goal[None], obstacles, scenario.bounds, r.radius_m)[0]:
        return float(np.hypot(*(goal - start))), np.stack([start, goal])
    free, xs, ys = _free_grid(obstacles, scenario.bounds, r.radius_m, h)
    s_cell, g_cell = _nearest_free(free, xs, ys, start, h), _nearest_free(free, xs, ys, goal, h)
    if s_cell is None or g_cell is None:
        return math.inf, np.empty((0, 2))
    cells = _grid_path(free, s_cell, g_cell, h)
    if cells is None:
        return math.inf, np.empty((0, 2))
    nx = free.shape[1]
    pts = np.array([[xs[c % nx], ys[c // nx]] for c in cells])
    pts = np.concatenate([start[None], pts, goal[None]])
    taut = _pull(pts, obstacles, scenario.bounds, r.radius_m)
    if taut is None:  # only when start or goal sits in a pocket the grid's margin closed
        return math.inf, np.empty((0, 2))
    return float(np.hypot(*np.diff(taut, axis=0).T).sum()), taut
