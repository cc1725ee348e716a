"""Fusion of the global path with the local controller (Sec. 6): key nodes as successive local
goals, a densely resampled path for the offset term, and the goal checker.

The key nodes P1 … Pn+1 of the global path are the local goals G1 … Gn in turn, starting with the
node after the robot's projection on the path when the path is adopted (node 1 for a path that
starts at the pose; further on for one taken on mid-run, e.g. after a restart). The robot switches
to the next one when it comes within `local_goal_radius_m`, or when it has passed the node along
the path (its projection on the segment into the node lies beyond the node) while within
`pass_radius_m` of it. Nothing stops at a switch: the velocity and heading carry on into the next
local path, which is the paper's "θ(i+1)S = θiG" rule in a controller that never halts.
"""
from __future__ import annotations

import math

import numpy as np

from wolfnav.world.geometry import segment_point_distance


def resample(path: np.ndarray, step_m: float) -> np.ndarray:
    """The polyline through `path` (K, 2) sampled every step_m or less, ends included."""
    if path.shape[0] < 2:
        return path.copy()
    seg = np.diff(path, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    pieces = [path[:1]]
    for p, d, n in zip(path[:-1], seg, np.maximum(np.ceil(length / step_m), 1).astype(int)):
        pieces.append(p + d * (np.arange(1, n + 1) / n)[:, None])
    return np.concatenate(pieces)


# Above this many segments (a Nav2 planner's path, a pose every few cm) the Q x segments work of
# resampled_distance outgrows a KD-tree over the samples; scipy.spatial is imported for those only.
KD_TREE_ABOVE = 32


def resampled_distance(path: np.ndarray, step_m: float, query: np.ndarray) -> np.ndarray:
    """Least distance (Q,) from each query point (Q, 2) to the points of resample(path, step_m), to
    the bit, without building them: along one segment the samples are evenly spaced and the distance
    to them is convex in their index, so the nearest sample of a segment is one of the two that
    bracket the query's projection on it. Each sample is computed as `resample` computes it. Q x
    segments work. A KD-tree over the samples answers the same, but its import (scipy.spatial) cost
    a controller 0.45 s of CPU at every start, for the few segments a wolfnav plan has."""
    q = np.asarray(query, dtype=float).reshape(-1, 2)
    dx, dy = q[:, 0] - path[0, 0], q[:, 1] - path[0, 1]
    best = np.sqrt(dx * dx + dy * dy)  # the first sample
    if path.shape[0] < 2 or q.shape[0] == 0:
        return best
    seg = np.diff(path, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    n = np.maximum(np.ceil(length / step_m), 1).astype(int)  # samples 1..n of a segment (0 is the one before)
    px, py, ex, ey = path[:-1, 0], path[:-1, 1], seg[:, 0], seg[:, 1]
    qx, qy = q[:, 0, None], q[:, 1, None]  # (Q, 1) against (K,) segments
    t = ((qx - px) * ex + (qy - py) * ey) / np.maximum(length * length, 1e-300) * n  # projection, in samples
    lo = np.clip(np.floor(t), 1, n)
    for i in (lo, np.minimum(lo + 1, n)):
        frac = i / n
        dx = qx - (px + ex * frac)
        dy = qy - (py + ey * frac)
        np.minimum(best, np.sqrt(dx * dx + dy * dy).min(axis=1), out=best)
    return best


class GlobalPath:
    """A global path start→goal: its key nodes and its dense resampling."""

    def __init__(self, waypoints, resample_m: float):
        self.nodes = np.asarray(waypoints, dtype=float).reshape(-1, 2)
        self.resample_m = resample_m
        self.dense = resample(self.nodes, resample_m)
        self.tree = None
        if self.nodes.shape[0] - 1 > KD_TREE_ABOVE:
            from scipy.spatial import cKDTree  # once per process, on the first dense path (~0.45 s)

            self.tree = cKDTree(self.dense)
        seg = np.hypot(*np.diff(self.nodes, axis=0).T) if self.nodes.shape[0] > 1 else np.zeros(0)
        self.remaining_after = np.concatenate((np.cumsum(seg[::-1])[::-1], [0.0]))  # from node i to goal

    def distance(self, xy: np.ndarray) -> np.ndarray:
        """Least distance from each point (..., 2) to the path's dense nodes: (30)-(32)."""
        if self.tree is not None:
            return self.tree.query(xy.reshape(-1, 2))[0].reshape(xy.shape[:-1])
        return resampled_distance(self.nodes, self.resample_m, xy).reshape(xy.shape[:-1])

    def same(self, waypoints) -> bool:
        other = np.asarray(waypoints, dtype=float).reshape(-1, 2)
        return other.shape == self.nodes.shape and bool(np.all(other == self.nodes))


class LocalGoals:
    """Which key node of the path is the current local goal (Sec. 6)."""

    def __init__(self, path: GlobalPath, switch_radius_m: float, pass_radius_m: float, xy=None):
        """xy: where the robot is when it adopts the path. The first local goal is then the key
        node after the robot's projection on the path, not node 1: a path taken on mid-run (a
        restarted controller's latched plan) may start far behind the robot (chaos run 41 took a
        node 5.9 m back and looped round the map). A path that starts at the pose gives node 1."""
        self.path = path
        self.switch_radius_m = switch_radius_m
        self.pass_radius_m = pass_radius_m
        self.index = min(1, path.nodes.shape[0] - 1)  # node 0 is the start
        if xy is not None:
            self.index = self.after_projection(xy)

    def after_projection(self, xy) -> int:
        """The key node ending the segment that holds the point of the path nearest xy (on a tie,
        the later segment: a robot standing on node i is past it)."""
        nodes = self.path.nodes
        if nodes.shape[0] < 2:
            return 0
        d = segment_point_distance(nodes[:-1], np.diff(nodes, axis=0), xy)
        return int(np.flatnonzero(d <= d.min() + 1e-9)[-1]) + 1

    def update(self, xy) -> int:
        """Advance past every node already reached or passed; return the current index."""
        nodes = self.path.nodes
        last = nodes.shape[0] - 1
        p = np.asarray(xy, dtype=float)
        while self.index < last and self._done(p, self.index):
            self.index += 1
        return self.index

    def _done(self, p: np.ndarray, i: int) -> bool:
        node = self.path.nodes[i]
        dist = math.hypot(*(p - node))
        if dist <= self.switch_radius_m:
            return True
        if i == 0 or dist > self.pass_radius_m:
            return False
        prev = self.path.nodes[i - 1]
        seg = node - prev
        return float(np.dot(p - node, seg)) > 0.0  # beyond the node along the segment into it

    @property
    def goal(self) -> np.ndarray:
        return self.path.nodes[self.index]

    @property
    def next_goal(self) -> np.ndarray | None:
        nodes = self.path.nodes
        return nodes[self.index + 1] if self.index + 1 < nodes.shape[0] else None

    def remaining_m(self, xy) -> float:
        """Distance left: to the local goal, then along the key nodes to the end."""
        return math.hypot(*(np.asarray(xy, dtype=float) - self.goal)) + float(self.path.remaining_after[self.index])


def goal_reached(xy, goal, tolerance_m: float) -> bool:
    """The goal checker: the robot's centre within the scenario's tolerance of the goal."""
    return math.hypot(xy[0] - goal[0], xy[1] - goal[1]) <= tolerance_m
