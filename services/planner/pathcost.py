"""The cost of a batch of candidate paths on an occupancy grid, from a precomputed clearance field.

A candidate is a decision vector of 2W numbers, the W intermediate waypoints (x1, y1, x2, y2, ...)
between a fixed start and goal (Sec. 7.1). Its cost is

    length + w_depth * integral(depth ds) + w_inside * (length inside) + w_flag * [any sample inside]

where depth = max(0, r_infl - clearance) at samples taken along every segment at most
`step_m` apart (half a cell by default), r_infl = robot radius + margin. The clearance at a sample
is interpolated bilinearly between cell centers, read from a table at half-cell spacing computed
once per map (`ClearanceField.lut`): one gather per sample, and steps of a quarter of the old
cell staircase; points off the map count as inside an obstacle. The depth terms give the
optimizer a slope out of obstacles; the flag (scaled to the start-goal distance) makes every
infeasible path cost more than any feasible one up to twice the straight line. A feasible path's
cost is its length.
"""
from __future__ import annotations

import math
import os
import time
from collections import OrderedDict
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import ndimage

from wolfnav.mapgrid import Grid


@dataclass(frozen=True)
class ClearanceField:
    """Signed distance (m) from each cell center to the nearest obstacle boundary; negative inside.

    From scipy's Euclidean distance transform between cell centers, less half a cell so the zero
    lies about on the boundary between free and occupied cells. Unknown cells count as occupied.
    """

    clearance_m: np.ndarray  # float64 (height, width)
    resolution_m: float
    origin: tuple[float, float]

    @property
    def shape(self) -> tuple[int, int]:
        return self.clearance_m.shape

    def lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Clearance at world points (nearest cell); points off the map read the nearest edge cell."""
        h, w = self.clearance_m.shape
        col = np.clip(((x - self.origin[0]) / self.resolution_m).astype(np.int64), 0, w - 1)
        row = np.clip(((y - self.origin[1]) / self.resolution_m).astype(np.int64), 0, h - 1)
        return self.clearance_m.ravel()[row * w + col]

    LUT_SUB = 2  # lookup-table cells per grid cell and axis (half-cell spacing)

    @cached_property
    def lut(self) -> np.ndarray:
        """The clearance interpolated bilinearly between cell centers, tabulated at the centers of a
        grid LUT_SUB times finer, with a one-entry border of -resolution (off the map = inside an
        obstacle). Computed once per field (and the field once per map): a sample's clearance is
        then one gather (`PathCost.measure`), accurate to a quarter cell."""
        h, w = self.clearance_m.shape
        k = self.LUT_SUB
        rows = (np.arange(h * k) + 0.5) / k - 0.5
        cols = (np.arange(w * k) + 0.5) / k - 0.5
        rr, cc = np.meshgrid(rows, cols, indexing="ij")
        fine = ndimage.map_coordinates(self.clearance_m, [rr, cc], order=1, mode="nearest")
        out = np.full((h * k + 2, w * k + 2), -self.resolution_m, dtype=np.float32)
        out[1:-1, 1:-1] = fine
        return out

    def lut_lookup(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Clearance from `lut` at table coordinates u = (x - x0) LUT_SUB / res + 1 (v likewise)."""
        t = self.lut
        hh, ww = t.shape
        c = np.clip(u.astype(np.int32), 0, ww - 1)
        r = np.clip(v.astype(np.int32), 0, hh - 1)
        return t.ravel()[r * ww + c]

    def interpolate(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Clearance at world points (any shape) from `lut`; off the map: -res."""
        k = self.LUT_SUB / self.resolution_m
        u = (np.asarray(x, dtype=float) - self.origin[0]) * k + 1.0
        v = (np.asarray(y, dtype=float) - self.origin[1]) * k + 1.0
        # below 0 the int cast truncates toward 0: keep those in the border
        return self.lut_lookup(np.maximum(u, 0.0), np.maximum(v, 0.0)).astype(float)

    def contains(self, xy) -> bool:
        h, w = self.clearance_m.shape
        c = (xy[0] - self.origin[0]) / self.resolution_m
        r = (xy[1] - self.origin[1]) / self.resolution_m
        return 0 <= c < w and 0 <= r < h


def _grid_key(grid: Grid) -> tuple:
    data = np.ascontiguousarray(grid.data)
    return (data.shape, hash(data.tobytes()), float(grid.resolution_m), tuple(map(float, grid.origin)))


_FIELDS: OrderedDict[tuple, ClearanceField] = OrderedDict()
_LABELS: OrderedDict[tuple, np.ndarray] = OrderedDict()
_CACHE_SIZE = 8


def _cached(cache: OrderedDict, key, make):
    if key in cache:
        cache.move_to_end(key)
        return cache[key]
    value = cache[key] = make()
    if len(cache) > _CACHE_SIZE:
        cache.popitem(last=False)
    return value


def clearance_field(grid: Grid) -> ClearanceField:
    """The grid's ClearanceField, computed once per map content (a small LRU cache)."""
    def make():
        occ = grid.occupied()
        res = float(grid.resolution_m)
        if not occ.any():
            outside = np.full(occ.shape, np.hypot(*occ.shape) * res)
        else:
            outside = ndimage.distance_transform_edt(~occ) * res
        inside = ndimage.distance_transform_edt(occ) * res if (~occ).any() else np.full(occ.shape, np.inf)
        signed = np.where(occ, -(inside - 0.5 * res), outside - 0.5 * res)
        return ClearanceField(signed, res, (float(grid.origin[0]), float(grid.origin[1])))
    return _cached(_FIELDS, _grid_key(grid), make)


def free_labels(grid: Grid, inflation_m: float) -> np.ndarray:
    """Connected components (8-connected) of the cells with clearance >= inflation_m; 0 = not free."""
    def make():
        free = clearance_field(grid).clearance_m >= inflation_m
        labels, _ = ndimage.label(free, structure=np.ones((3, 3), dtype=bool))
        return labels
    return _cached(_LABELS, (_grid_key(grid), float(inflation_m)), make)


@dataclass(frozen=True)
class PathCostWeights:
    depth_per_m: float = 10.0  # w_depth, on integral(depth ds) [m^2]
    inside: float = 1.0  # w_inside, on the length inside the inflated obstacles [m]
    flag_per_m: float = 1.0  # w_flag = this x |goal - start|, once per infeasible path


class PathCost:
    """Batch cost of paths start -> W waypoints -> goal; call it with an (N, 2W) array.

    Waypoint i of a decision vector x is `offset_i + x_i @ frame` (x_i = (x[2i], x[2i+1])). With the
    defaults (no offset, identity frame) x holds the waypoints' world coordinates. `offset` (2W,)
    puts the origin on a reference path (the straight line start -> goal in core.py); `frame` (2, 2),
    rows orthonormal, turns the axes: rows (along, normal) of the line make x_i the waypoint's
    offset along and across the line, in meters.
    """

    def __init__(self, field: ClearanceField, start, goal, inflation_m: float,
                 step_m: float | None = None, weights: PathCostWeights = PathCostWeights(),
                 offset: np.ndarray | None = None, frame: np.ndarray | None = None, lookup: str = "cell",
                 jit: bool | None = None, soft: np.ndarray | None = None):
        if lookup not in ("cell", "table"):
            raise ValueError(f"unknown lookup {lookup!r}; choose cell or table")
        self.lookup = lookup
        # lookup="cell" by the numba kernel, where numba is there: None = once it pays (KERNEL_AFTER_S),
        # True = at once, False = numpy only
        self.jit = jit
        self.field = field
        self.offset = None if offset is None else np.asarray(offset, dtype=float).ravel()
        self.frame = None if frame is None else np.asarray(frame, dtype=float).reshape(2, 2)
        self.start = np.asarray(start, dtype=float)
        self.goal = np.asarray(goal, dtype=float)
        self.inflation_m = float(inflation_m)
        self.step_m = float(step_m) if step_m else 0.5 * field.resolution_m
        self.weights = weights
        # soft: per-cell cost per metre (wolfnav.costmap's soft zone), paid by every sample on top of
        # the length; inflation_m is then the lethal radius. None: the paper's cost, unchanged
        self.soft = None if soft is None else np.ascontiguousarray(soft, dtype=np.float64)
        if self.soft is not None and (lookup != "cell" or self.soft.shape != field.shape):
            raise ValueError("soft costs need lookup='cell' and the clearance field's shape")
        self.flag = weights.flag_per_m * max(float(np.linalg.norm(self.goal - self.start)), field.resolution_m)

    def points(self, X: np.ndarray) -> np.ndarray:
        """(N, 2W) decision vectors -> (N, W+2, 2) polylines from start to goal."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        n = len(X)
        mid = X.reshape(n, -1, 2)
        if self.frame is not None:
            mid = mid @ self.frame
        out = np.empty((n, mid.shape[1] + 2, 2))
        out[:, 0], out[:, -1] = self.start, self.goal
        if self.offset is not None:
            np.add(mid, self.offset.reshape(-1, 2), out=out[:, 1:-1])
        else:
            out[:, 1:-1] = mid
        return out

    def to_decision(self, P: np.ndarray) -> np.ndarray:
        """The inverse of `points` on the intermediate waypoints: (N, W, 2) world points -> (N, 2W)."""
        P = np.asarray(P, dtype=float)
        if self.offset is not None:
            P = P - self.offset.reshape(-1, 2)
        if self.frame is not None:
            P = P @ self.frame.T
        return P.reshape(len(P), -1)

    def measure(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(length, integral of depth, length inside, samples inside) of `measure_all`."""
        return self.measure_all(P)[:4]

    def measure_all(self, P: np.ndarray) -> tuple[np.ndarray, ...]:
        """Polylines (N, M, 2) -> (length, integral of depth, length inside, samples inside), each (N,).

        lookup="cell" (the default): `_measure_cells`, the nearest cell's clearance. lookup="table":
        the bilinear table `ClearanceField.lut`, sampled as follows. A segment of length L gets c = ceil(L / step_m) + 1 samples, at arc lengths 0, step_m,
        2 step_m, ... and its end point, so a segment's samples do not depend on the batch it is in
        (the feasibility check of one path agrees with the cost of the batch). All segments share
        one (N, M-1, S) array (S the largest c, the rest masked), one bilinear gather, no
        per-segment bookkeeping. A sample stands for ds = L / (c - 1).
        """
        P = np.asarray(P, dtype=float)
        if self.lookup == "cell":
            kernel = None if self.jit is False else _cells_kernel() if self.jit else _kernel_worth_it()
            if kernel and P.ndim == 3 and P.shape[0] and P.shape[1] > 1 and self.field.clearance_m.dtype == np.float64:
                out = self._measure_cells_jit(kernel, P)
                if out is not None:
                    return out
            t0 = time.perf_counter()
            out = self._measure_cells(P)
            _NUMPY_SPENT_S[0] += time.perf_counter() - t0
            return out
        n, m, _ = P.shape
        a = P[:, :-1]
        d = P[:, 1:] - a
        seg_len = np.hypot(d[..., 0], d[..., 1])  # (n, m-1)
        length = seg_len.sum(axis=1)
        last = np.ceil(seg_len / self.step_m)  # index of the end sample, c - 1
        j = np.arange(int(last.max()) + 1 if last.size else 1, dtype=float)
        t = np.minimum(j * (self.step_m / np.maximum(seg_len, 1e-300))[..., None], 1.0)
        f = self.field
        k = f.LUT_SUB / f.resolution_m
        hh, ww = f.lut.shape
        # table coordinates; vertices clipped into the table (its border reads as inside), so every
        # sample, a convex combination of two vertices, indexes the table without a per-sample clip
        Pu = np.empty_like(P)
        Pu[..., 0] = np.clip((P[..., 0] - f.origin[0]) * k + 1.0, 0.0, ww - 1.0)
        Pu[..., 1] = np.clip((P[..., 1] - f.origin[1]) * k + 1.0, 0.0, hh - 1.0)
        a_u, d_u = Pu[:, :-1], Pu[:, 1:] - Pu[:, :-1]
        col = (a_u[..., 0, None] + d_u[..., 0, None] * t).astype(np.int32)
        row = (a_u[..., 1, None] + d_u[..., 1, None] * t).astype(np.int32)
        clear = f.lut.ravel()[row * ww + col]  # (n, m-1, S)
        valid = j <= last[..., None]
        depth = np.where(valid, np.maximum(self.inflation_m - clear, 0.0), 0.0)
        inside = depth > 0.0
        ds = seg_len / np.maximum(last, 1.0)  # (n, m-1)
        pen = np.einsum("ijk,ij->i", depth, ds)
        in_len = np.einsum("ijk,ij->i", inside.astype(float), ds)
        in_count = inside.reshape(n, -1).sum(axis=1)
        return length, pen, in_len, in_count, np.zeros(n)

    def _measure_cells(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """`measure` with lookup="cell": the clearance of the cell a sample falls in (nearest cell).

        Every segment gets max(ceil(len/step), 1) + 1 samples (both ends included), all segments of all
        paths flattened into one array so the lookup is one fancy index. The numpy reference of
        `_cells_loop` (the numba kernel), and what runs without numba.
        """
        n, m, _ = P.shape
        f = self.field
        d = (P[:, 1:] - P[:, :-1]).reshape(-1, 2)
        seg_len = np.hypot(d[:, 0], d[:, 1])
        length = seg_len.reshape(n, m - 1).sum(axis=1)
        count = np.maximum(np.ceil(seg_len / self.step_m).astype(np.int64), 1) + 1
        # in cell units, so a sample's cell is its integer part (no clipping needed: every sample is
        # a convex combination of two in-map points and the map is a box)
        a_c = (P[:, :-1].reshape(-1, 2) - f.origin) / f.resolution_m
        d_c = d / f.resolution_m
        first = np.cumsum(count) - count
        inv = 1.0 / (count - 1)
        t = (np.arange(int(first[-1] + count[-1])) - np.repeat(first, count)) * np.repeat(inv, count)
        col = (np.repeat(a_c[:, 0], count) + t * np.repeat(d_c[:, 0], count)).astype(np.int64)
        row = (np.repeat(a_c[:, 1], count) + t * np.repeat(d_c[:, 1], count)).astype(np.int64)
        clear = f.clearance_m.ravel()[row * f.clearance_m.shape[1] + col]
        inside = np.flatnonzero(clear < self.inflation_m)
        seg = np.searchsorted(first, inside, side="right") - 1  # segment of each inside sample
        depth = self.inflation_m - clear[inside]
        ds = (seg_len * inv)[seg]
        owner = seg // (m - 1)
        pen = np.bincount(owner, weights=depth * ds, minlength=n)
        in_len = np.bincount(owner, weights=ds, minlength=n)
        in_count = np.bincount(owner, minlength=n)
        if self.soft is None:
            return length, pen, in_len, in_count, np.zeros(n)
        every = np.repeat(np.arange(len(count)) // (m - 1), count)
        soft = np.bincount(every, weights=self.soft.ravel()[row * f.clearance_m.shape[1] + col]
                           * np.repeat(seg_len * inv, count), minlength=n)
        return length, pen, in_len, in_count, soft

    def _measure_cells_jit(self, kernel, P: np.ndarray):
        """`_measure_cells` by the compiled `_cells_loop`; None when a sample falls off the map or a
        coordinate is not finite (then `_measure_cells` decides, as it always did)."""
        n, m, _ = P.shape
        f = self.field
        soft = _NO_SOFT if self.soft is None else self.soft
        seg_len, pen, in_len, in_count, soft_int, ok = kernel(
            np.ascontiguousarray(P), float(f.origin[0]), float(f.origin[1]), float(f.resolution_m), self.step_m,
            self.inflation_m, np.ascontiguousarray(f.clearance_m), soft)
        if not ok:
            return None
        # numpy's sum, not the kernel's: from 8 terms on it sums pairwise, so a loop would differ
        return seg_len.reshape(n, m - 1).sum(axis=1), pen, in_len, in_count, soft_int

    def cost_of_points(self, P: np.ndarray) -> np.ndarray:
        length, pen, in_len, in_count, soft = self.measure_all(P)
        w = self.weights
        cost = length + w.depth_per_m * pen + w.inside * in_len + self.flag * (in_count > 0)
        return cost if self.soft is None else cost + soft

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return self.cost_of_points(self.points(X))

    def feasible(self, P: np.ndarray) -> bool:
        """True when no sample of the polyline (M, 2) lies inside the inflated obstacles."""
        in_count = self.measure(np.asarray(P, dtype=float)[None])[3]
        return bool(in_count[0] == 0)

    def segment_clear(self, a, b) -> bool:
        return self.feasible(np.array([a, b], dtype=float))


_NO_SOFT = np.zeros((0, 0))  # the kernel's `soft` when there are no soft costs


def _cells_loop(P, ox, oy, res, step, infl, clearance, soft):
    """`PathCost._measure_cells` as one loop over samples, for numba (`_cells_kernel`); returns
    (segment lengths (N (M-1),), pen, in_len, in_count, soft integral, ok); `soft` (the clearance's
    shape, or (0, 0) for none) adds soft[cell] ds per sample, apart from the other sums. The same floating-point operations in
    the same order as the numpy version (t = k * (1 / (c - 1)), a + t d in cell units, truncated;
    sums over a path's inside samples in sample order, as `np.bincount` adds), so the results are
    bit-identical (tests/planner/test_pathcost.py). ok = False: a sample off the map or a segment
    length that is not finite; the caller then runs the numpy version."""
    n, m, _ = P.shape
    h, w = clearance.shape
    flat = clearance.ravel()
    seg_len = np.empty(n * (m - 1))
    pen = np.zeros(n)
    in_len = np.zeros(n)
    in_count = np.zeros(n, np.int64)
    soft_int = np.zeros(n)
    use_soft = soft.shape[0] > 0
    soft_flat = soft.ravel()
    for i in range(n):
        p = 0.0
        q = 0.0
        z = 0.0
        inside = 0
        for j in range(m - 1):
            x0 = P[i, j, 0]
            y0 = P[i, j, 1]
            dx = P[i, j + 1, 0] - x0
            dy = P[i, j + 1, 1] - y0
            length = math.hypot(dx, dy)
            if not length < math.inf:
                return seg_len, pen, in_len, in_count, soft_int, False
            seg_len[i * (m - 1) + j] = length
            c = max(int(math.ceil(length / step)), 1) + 1
            inv = 1.0 / (c - 1)
            ds = length * inv
            ax = (x0 - ox) / res
            ay = (y0 - oy) / res
            cx = dx / res
            cy = dy / res
            for k in range(c):
                t = k * inv
                col = int(ax + t * cx)
                row = int(ay + t * cy)
                if col < 0 or col >= w or row < 0 or row >= h:
                    return seg_len, pen, in_len, in_count, soft_int, False
                v = flat[row * w + col]
                if use_soft:
                    z += soft_flat[row * w + col] * ds
                if v < infl:
                    p += (infl - v) * ds
                    q += ds
                    inside += 1
        pen[i] = p
        in_len[i] = q
        in_count[i] = inside
        soft_int[i] = z
    return seg_len, pen, in_len, in_count, soft_int, True


_CELLS_KERNEL = None  # `_cells_loop` compiled; False: no numba, or WOLFNAV_NUMBA=0
# Loading the kernel (importing numba, reading its cache) costs a process about 0.4 to 0.5 s of CPU,
# as much as 6 to 12 plans save by it. So a process costs paths in numpy until the numpy lookups
# have taken that long, then loads the kernel (the rent-or-buy rule: never more than twice the
# better choice). Both give the same bits (`_cells_loop`), so when the switch comes changes no result.
KERNEL_AFTER_S = 0.4
_NUMPY_SPENT_S = [0.0]  # this process's time in the numpy lookups so far


def _kernel_worth_it():
    """The compiled kernel once it is loaded, or once the numpy lookups have cost KERNEL_AFTER_S;
    else None (numpy)."""
    if _CELLS_KERNEL is None and _NUMPY_SPENT_S[0] < KERNEL_AFTER_S:
        return None
    return _cells_kernel()


def _cells_kernel():
    """The numba-compiled `_cells_loop`, made on first use (numba is imported only by a process that
    costs a path). cache=True: the first process after a change of this file compiles it (~1.1 s)
    into __pycache__; later processes import numba and load it (~0.4 s together, once per process:
    `warm_up` does it ahead of the first plan). False where numba is not installed or WOLFNAV_NUMBA=0."""
    global _CELLS_KERNEL
    if _CELLS_KERNEL is None:
        _CELLS_KERNEL = compile_kernel(_cells_loop) or False
    return _CELLS_KERNEL


def compile_kernel(fn):
    """fn compiled by numba (cache=True, nogil), or None where numba is missing or WOLFNAV_NUMBA=0."""
    if os.environ.get("WOLFNAV_NUMBA", "1") == "0":
        return None
    try:
        import numba
    except ImportError:
        return None
    return numba.njit(cache=True, nogil=True)(fn)


def warm_up() -> str:
    """Load (or compile) the path-cost kernel now rather than when the numpy lookups have cost
    KERNEL_AFTER_S (for a process that will plan a great deal: a bench). Returns "cache" (loaded
    from numba's cache), "compiled" (no cache yet, or a stale one) or "numpy" (no numba)."""
    kernel = _cells_kernel()
    if not kernel:
        return "numpy"
    # the argument types of `PathCost._measure_cells_jit`'s call, so the plans reuse this compilation
    kernel(np.zeros((1, 2, 2)), 0.0, 0.0, 1.0, 0.5, 0.0, np.zeros((1, 1)), _NO_SOFT)
    return "cache" if sum(kernel.stats.cache_hits.values()) else "compiled"
