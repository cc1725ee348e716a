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
from scipy.spatial import cKDTree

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


class GlobalPath:
    """A global path start→goal: its key nodes and a KD-tree over its dense resampling."""

    def __init__(self, waypoints, resample_m: float):
        self.nodes = np.asarray(waypoints, dtype=float).reshape(-1, 2)
        self.dense = resample(self.nodes, resample_m)
        self.tree = cKDTree(self.dense)
        seg = np.hypot(*np.diff(self.nodes, axis=0).T) if self.nodes.shape[0] > 1 else np.zeros(0)
        self.remaining_after = np.concatenate((np.cumsum(seg[::-1])[::-1], [0.0]))  # from node i to goal

    def distance(self, xy: np.ndarray) -> np.ndarray:
        """Least distance from each point (..., 2) to the path's dense nodes: (30)-(32)."""
        d, _ = self.tree.query(xy.reshape(-1, 2))
        return d.reshape(xy.shape[:-1])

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
