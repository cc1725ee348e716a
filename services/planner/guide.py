"""The guide: a 16-connected A* on the costmap that decides reachability for the swarm planner.

Nodes are the cells outside the lethal zone (wolfnav.costmap: clearance >= r), edges join the 8
neighbours and the 8 knight moves (1, 2) cells away, an edge of length l costs
l (1 + mean soft cost of u, v and, for a knight move, the two cells its segment crosses), with c
the cell's soft cost per metre; the heuristic is the length of the shortest 16-connected move
sequence, admissible since every edge costs at least its length. Knight moves bring a cell path's
length within 2.7 % of the straight line in every direction (8 neighbours: 8.2 %), so the guide's
way round an obstacle is chosen on nearly true lengths; on a 57 m map they also made the search
2.5 x faster (the tighter heuristic expands fewer cells). A knight move needs the two cells it
crosses free, each 4-adjacent to one end, so the reachable cells are those of the 8 neighbours. So the search is resolution complete: it
returns no path only when no chain of non-lethal cells joins start and goal, which is what
`unreachable` then states. A diagonal step needs both side cells free too (no corner cutting): its
segment passes their shared corner, where a sample's rounding may put it in either side cell, so
the guide's polyline through cell centres is feasible for PathCost as it is. (Two free cells that
touch only at a corner are a pinch narrower than the grid can tell.)

`_astar_loop` is plain Python that numba compiles (heapq is supported there); without numba or with
WOLFNAV_NUMBA=0 it runs as Python, slower but with the same result.
"""
from __future__ import annotations

import heapq
import math

import numpy as np

from wolfnav.planner.pathcost import compile_kernel

_SQRT2 = math.sqrt(2.0)
_SQRT5 = math.sqrt(5.0)


def _astar_loop(free, soft, s, t):
    """Parents (flat cell -> previous flat cell, -1 unset) and the cost to t (inf: unreachable).
    free: (h, w) bool, soft: (h, w) cost per metre of cell size, s and t flat cell indices."""
    h, w = free.shape
    ffree = free.ravel()
    fsoft = soft.ravel()
    n = h * w
    g = np.full(n, np.inf)
    parent = np.full(n, -1, np.int64)
    closed = np.zeros(n, np.bool_)
    tr, tc = t // w, t % w
    g[s] = 0.0
    heap = [(0.0, 0.0, s)]
    # 16 neighbours: the 8 of the grid and the 8 knight moves (1, 2), whose segment crosses the two
    # cells a and b beside it; those must be free too
    dr = (-1, -1, -1, 0, 0, 1, 1, 1, -2, -2, -1, -1, 1, 1, 2, 2)
    dc = (-1, 0, 1, -1, 1, -1, 0, 1, -1, 1, -2, 2, -2, 2, -1, 1)
    length = (_SQRT2, 1.0, _SQRT2, 1.0, 1.0, _SQRT2, 1.0, _SQRT2,
               _SQRT5, _SQRT5, _SQRT5, _SQRT5, _SQRT5, _SQRT5, _SQRT5, _SQRT5)
    while len(heap) > 0:
        _, gu, u = heapq.heappop(heap)
        if closed[u]:
            continue
        closed[u] = True
        if u == t:
            break
        ur, uc = u // w, u % w
        for k in range(16):
            vr = ur + dr[k]
            vc = uc + dc[k]
            if vr < 0 or vr >= h or vc < 0 or vc >= w:
                continue
            v = vr * w + vc
            if not ffree[v] or closed[v]:
                continue
            if k < 8:
                if dr[k] != 0 and dc[k] != 0:  # a diagonal: both side cells (no corner cutting)
                    a, b = ur * w + vc, vr * w + uc
                    if not ffree[a] or not ffree[b]:
                        continue
                ng = gu + length[k] * (1.0 + 0.5 * (fsoft[u] + fsoft[v]))
            else:
                if abs(dc[k]) == 2:  # the two cells of the middle column
                    mc = uc + dc[k] // 2
                    a, b = ur * w + mc, vr * w + mc
                else:
                    mr = ur + dr[k] // 2
                    a, b = mr * w + uc, mr * w + vc
                if not ffree[a] or not ffree[b]:
                    continue
                ng = gu + length[k] * (1.0 + 0.25 * (fsoft[u] + fsoft[v] + fsoft[a] + fsoft[b]))
            if ng < g[v]:
                g[v] = ng
                parent[v] = u
                # heuristic: the shortest 16-connected move sequence over the cells left, admissible
                # and consistent (the octile distance overestimates a knight move)
                a, b = abs(vr - tr), abs(vc - tc)
                if a < b:
                    a, b = b, a
                heur = b * _SQRT5 + (a - 2 * b) if 2 * b <= a else (a - b) * _SQRT5 + (2 * b - a) * _SQRT2
                heapq.heappush(heap, (ng + heur, ng, v))
    return parent, g[t]


_KERNEL = None  # `_astar_loop` compiled; False: numba missing or WOLFNAV_NUMBA=0


def _kernel():
    global _KERNEL
    if _KERNEL is None:
        _KERNEL = compile_kernel(_astar_loop) or False
    return _KERNEL or _astar_loop


def warm_up() -> None:
    """Load (or compile) the search kernel now, not in the first plan."""
    _kernel()(np.ones((2, 2), np.bool_), np.zeros((2, 2)), 0, 3)


def astar_cells(free: np.ndarray, soft_per_m: np.ndarray, start_rc, goal_rc) -> np.ndarray | None:
    """(M, 2) (row, col) cells from start to goal, or None when no path of free cells exists."""
    h, w = free.shape
    s = int(start_rc[0]) * w + int(start_rc[1])
    t = int(goal_rc[0]) * w + int(goal_rc[1])
    if not (free.ravel()[s] and free.ravel()[t]):
        return None
    # costs in cell units: a cell's soft cost per metre is the same per cell length
    parent, cost = _kernel()(np.ascontiguousarray(free, np.bool_), np.ascontiguousarray(soft_per_m, np.float64), s, t)
    if not math.isfinite(cost):
        return None
    chain = [t]
    while chain[-1] != s:
        chain.append(int(parent[chain[-1]]))
    flat = np.array(chain[::-1], dtype=np.int64)
    return np.stack([flat // w, flat % w], axis=1)


def turning_points(points: np.ndarray) -> np.ndarray:
    """The polyline without its collinear inner vertices (the guide's shape, before shortcutting)."""
    P = np.asarray(points, float)
    if len(P) <= 2:
        return P
    d = np.diff(P, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    keep = np.concatenate([[True], np.abs(cross) > 1e-12, [True]])
    return P[keep]
