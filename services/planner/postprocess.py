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

