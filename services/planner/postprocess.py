"""Optional clean-up of a feasible path: greedy shortcutting (never longer, stays feasible).

Reported apart from the optimizer's own path, so the comparison with the paper stays honest.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

SegmentClear = Callable[[np.ndarray, np.ndarray], bool]


def shortcut(points: np.ndarray, segment_clear: SegmentClear) -> np.ndarray:
    """From each kept point, jump to the farthest later point it sees directly.

    By the triangle inequality the result is never longer than the input; every new segment is
    checked with `segment_clear`, so a feasible path stays feasible. Start and goal are kept.
    """
    P = np.asarray(points, dtype=float)
    if len(P) <= 2:
        return P.copy()
    kept = [0]
    i = 0
    while i < len(P) - 1:
        j = len(P) - 1
        while j > i + 1 and not segment_clear(P[i], P[j]):
            j -= 1
        kept.append(j)
        i = j
    return P[kept]


BatchPathCost = Callable[[np.ndarray], np.ndarray]  # (N, M, 2) polylines -> (N,) costs

# the 8 compass directions, unit length
_DIRECTIONS = np.array([(np.cos(a), np.sin(a)) for a in np.arange(8) * (np.pi / 4)])


def refine(points: np.ndarray, cost_of_points: BatchPathCost, step_m: float, min_step_m: float,
           max_rounds: int = 200) -> np.ndarray:
    """Pattern search on the inner vertices: never costlier, start and goal fixed.

    Each round tries every inner vertex moved by `step` in each of 8 directions, all in one batch
    call of `cost_of_points`, and takes the single best move if it lowers the cost; when no move
    does, the step halves, down to `min_step_m`. With the planner's path cost (length for a
    feasible path, more than any feasible path up to twice the straight line for an infeasible
    one) a feasible path stays feasible and only gets shorter: vertices slide to the inflated
    obstacles' edges, which shortcutting alone cannot do.

    A move changes only the two segments at its vertex, and the path cost is a sum over segments
    (plus a flag once per path with a sample inside, which a feasible path has not): so on a
    feasible path each move is costed as those two segments, a 3-point path, against the same two
    before it, not as the whole path (on a 76 m path of 9 vertices, 4 x fewer samples). A segment's
    samples do not depend on the batch it is in, so the costs are those of the whole path up to the
    order of the sums. An infeasible path is costed whole, as the flag needs.
    """
    P = np.array(points, dtype=float)
    inner = len(P) - 2
    if inner < 1:
        return P
    best = float(cost_of_points(P[None])[0])
    step = float(step_m)
    moves = np.repeat(np.arange(1, inner + 1), len(_DIRECTIONS))
    offsets = np.tile(_DIRECTIONS, (inner, 1))
    rows = np.arange(len(moves))
    # the flag-free cost of a path is its segments' sum: cost(P) - sum(costs of P's segments) = 0
    local = _segments_sum_is_cost(P, cost_of_points, best)
    before = None  # (inner,) each vertex's two segments, costed again only when the path moves
    for _ in range(max_rounds):
        if step < min_step_m:
            break
        if local:
            if before is None:
                before = cost_of_points(np.stack([P[:-2], P[1:-1], P[2:]], axis=1))
            windows = np.stack([P[moves - 1], P[moves] + step * offsets, P[moves + 1]], axis=1)
            delta = cost_of_points(windows) - before[moves - 1]
            i = int(np.argmin(delta))
            if delta[i] < -1e-9:
                P = P.copy()
                P[moves[i]] += step * offsets[i]
                best += float(delta[i])
                before = None
            else:
                step *= 0.5
            continue
        cand = np.repeat(P[None], len(moves), axis=0)
        cand[rows, moves] += step * offsets
        costs = cost_of_points(cand)
        i = int(np.argmin(costs))
        if costs[i] < best - 1e-9:
            P, best = cand[i], float(costs[i])
        else:
            step *= 0.5
    return P


def _segments_sum_is_cost(P: np.ndarray, cost_of_points: BatchPathCost, whole: float) -> bool:
    """True when the path's cost is the sum of its segments' costs (no once-per-path flag in it)."""
    segs = cost_of_points(np.stack([P[:-1], P[1:]], axis=1))
    return bool(abs(float(segs.sum()) - whole) <= 1e-9 * max(1.0, abs(whole)))
