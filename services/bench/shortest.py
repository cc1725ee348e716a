"""The exact shortest collision-free path through a scenario's static obstacles (visibility graph).

Each obstacle is grown by the inflation radius r: a disc of radius R becomes one of radius R + r,
a box becomes a rounded box (its Minkowski sum with a disc of radius r). Graph nodes are the
vertices of polygons *circumscribing* the round parts (every chord between neighbouring vertices
just touches the arc), plus start and goal; an edge joins two nodes when the segment between
them keeps a clearance >= r from every obstacle's exact shape and stays r inside the bounds. The
shortest path is Dijkstra's (scipy.sparse.csgraph) over those edges. It is an upper bound on the
true optimum that converges to it as `arc_step_rad` shrinks (2 degrees: within ~2e-4 relative).

Used by `wolfnav bench planning` for the ratio of each planner's length to the best possible one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from wolfnav.world.geometry import segment_point_distance
from wolfnav.world.model import Obstacle

_TOL = 1e-7  # clearance tolerance [m]: tangent chords touch the grown shape exactly


@dataclass
class ShortestPath:
    length_m: float  # inf when start and goal are not connected
    points: np.ndarray  # (M, 2) start -> goal; (0, 2) when not connected
    nodes: int  # visibility-graph size, for the record


def _to_box_frame(p: np.ndarray, ob: Obstacle) -> np.ndarray:
    c, s = math.cos(ob.angle_rad), math.sin(ob.angle_rad)
    q = p - np.asarray(ob.center)
    return np.stack([q[..., 0] * c + q[..., 1] * s, -q[..., 0] * s + q[..., 1] * c], axis=-1)


def _box_point_distance(p: np.ndarray, hw: float, hh: float) -> np.ndarray:
    return np.hypot(np.maximum(np.abs(p[..., 0]) - hw, 0.0), np.maximum(np.abs(p[..., 1]) - hh, 0.0))


def segment_clearance(a: np.ndarray, b: np.ndarray, ob: Obstacle) -> np.ndarray:
    """Exact distance between the segments a[i] -> b[i] and the obstacle's shape (0 when they cross)."""
    if ob.kind == "circle":
        return np.maximum(segment_point_distance(a, b - a, np.asarray(ob.center)) - ob.radius_m, 0.0)
    hw, hh = 0.5 * ob.size[0], 0.5 * ob.size[1]
    u0, u1 = _to_box_frame(a, ob), _to_box_frame(b, ob)
    d = u1 - u0
    # Liang-Barsky: does the segment cross the rectangle?
    t0, t1 = np.zeros(len(a)), np.ones(len(a))
    crosses = np.ones(len(a), dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for p, q in ((-d[:, 0], u0[:, 0] + hw), (d[:, 0], hw - u0[:, 0]),
                     (-d[:, 1], u0[:, 1] + hh), (d[:, 1], hh - u0[:, 1])):
            r = q / p
            t0 = np.where(p < 0, np.maximum(t0, r), t0)
            t1 = np.where(p > 0, np.minimum(t1, r), t1)
            crosses &= ~((p == 0) & (q < 0))
    crosses &= t0 <= t1
    dist = np.minimum(_box_point_distance(u0, hw, hh), _box_point_distance(u1, hw, hh))
    for cx, cy in ((hw, hh), (-hw, hh), (-hw, -hh), (hw, -hh)):
        dist = np.minimum(dist, segment_point_distance(u0, d, np.array([cx, cy])))
    return np.where(crosses, 0.0, dist)


def _arc(center, radius: float, theta0: float, span: float, step: float) -> np.ndarray:
    """Vertices of the polygon circumscribing an arc: the two ends on it, m inner vertices outside."""
    m = max(int(math.ceil(span / step)), 1)
    delta = span / m
    rho = radius / math.cos(0.5 * delta) * (1 + 1e-12)
    th = theta0 + (np.arange(m) + 0.5) * delta
    pts = [np.stack([np.cos(th), np.sin(th)], axis=1) * rho]
    if span < 2 * math.pi:
        ends = np.array([theta0, theta0 + span])
        pts.append(np.stack([np.cos(ends), np.sin(ends)], axis=1) * radius * (1 + 1e-12))
    return np.asarray(center) + np.concatenate(pts)


def obstacle_nodes(ob: Obstacle, inflation_m: float, step: float) -> np.ndarray:
    if ob.kind == "circle":
        return _arc(ob.center, ob.radius_m + inflation_m, 0.0, 2 * math.pi, step)
    hw, hh = 0.5 * ob.size[0], 0.5 * ob.size[1]
    c, s = math.cos(ob.angle_rad), math.sin(ob.angle_rad)
    pts = []
    for k, (cx, cy) in enumerate(((hw, hh), (-hw, hh), (-hw, -hh), (hw, -hh))):
        local = _arc((cx, cy), inflation_m, k * math.pi / 2, math.pi / 2, step)
        pts.append(np.asarray(ob.center) + local @ np.array([[c, s], [-s, c]]))
    return np.concatenate(pts)


def shortest_path(obstacles, bounds, start, goal, inflation_m: float,
                  arc_step_rad: float = math.radians(2.0)) -> ShortestPath:
    """Shortest path start -> goal keeping `inflation_m` from every obstacle and the bounds' walls."""
    xmin, ymin, xmax, ymax = bounds
    obstacles = [o for o in obstacles if not o.moving]
    nodes = [np.array([start, goal], dtype=float)] + [obstacle_nodes(o, inflation_m, arc_step_rad) for o in obstacles]
    V = np.concatenate(nodes)
    ok = ((V[:, 0] >= xmin + inflation_m - _TOL) & (V[:, 0] <= xmax - inflation_m + _TOL)
          & (V[:, 1] >= ymin + inflation_m - _TOL) & (V[:, 1] <= ymax - inflation_m + _TOL))
    for o in obstacles:
        ok &= segment_clearance(V, V, o) >= inflation_m - _TOL
    ok[:2] = True  # start and goal are checked by the caller
    V = V[ok]
    i, j = np.triu_indices(len(V), k=1)
    keep = np.ones(len(i), dtype=bool)
    for o in obstacles:  # bounds need no check: the free box is convex and every node is inside it
        idx = np.flatnonzero(keep)
        keep[idx] = segment_clearance(V[i[idx]], V[j[idx]], o) >= inflation_m - _TOL
    i, j = i[keep], j[keep]
    w = np.hypot(*(V[j] - V[i]).T)
    graph = coo_matrix((w, (i, j)), shape=(len(V), len(V))).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        return ShortestPath(math.inf, np.empty((0, 2)), len(V))
    path = [1]
    while path[-1] != 0:
        path.append(int(pred[path[-1]]))
    return ShortestPath(float(dist[1]), V[path[::-1]], len(V))


def scenario_shortest_path(scenario, inflation_m: float, **kw) -> ShortestPath:
    """shortest_path over a Scenario's static obstacles, robot start and goal."""
    return shortest_path(scenario.static_obstacles, scenario.bounds, scenario.robot.start,
                         scenario.robot.goal, inflation_m, **kw)
