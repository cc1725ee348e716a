"""Trajectory critics, in the manner of Nav2 DWB: each has a name, a weight and
`score(candidates, context) -> raw cost per candidate` (>= 0, lower is better).

The controller normalises every critic's raw costs over the admissible candidates to [0, 1]
(min-max, with a per-critic `resolution` below which a spread is not stretched to the full range),
multiplies by `weight_in(context)` and sums: formula (25) for dwa, (33) for idwa. The paper prints
Obs and Vel as goods; here each is turned into a cost (docs/formulas.md, Sec. 4).

A new term is a new subclass; the paper's additions are `AdaptiveSpeedCritic` (ξ replaces the
speed weight, (29)) and `PathOffsetCritic` (Mis, (30)-(32)).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wolfnav.controller.fusion import GlobalPath
from wolfnav.world.geometry import wrap_angle


@dataclass
class Candidates:
    """All sampled (v, ω) pairs of one step and their rollouts (world frame)."""

    v: np.ndarray  # (N,) m/s
    w: np.ndarray  # (N,) rad/s
    poses: np.ndarray  # (N, T + 1, 3) x, y, θ; index 0 is the current pose
    clearance: np.ndarray  # (N,) least surface clearance along the rollout, m (+inf: nothing near)
    admissible: np.ndarray  # (N,) bool: (24) and no contact within the horizon
    contact: np.ndarray | None = None  # (N,) index of the last pose before a contact (T: none)
    at: np.ndarray | None = None  # (N,) pose index where Head and Mis are taken (evaluation_index)
    scores: dict[str, np.ndarray] = field(default_factory=dict)  # weighted, normalised, per critic
    total: np.ndarray | None = None  # (N,) summed cost, +inf where not admissible


@dataclass
class Context:
    """What the critics may read besides the candidates."""

    target: np.ndarray  # (2,) the local goal (dwa: the final goal)
    reach_radius_m: float  # a rollout that comes this near the target has reached it
    next_target: np.ndarray | None  # the key node after the target; None when the target is the goal
    v_max_mps: float
    path: GlobalPath | None = None
    xi: float = 1.0  # the adaptive speed weight of this step (29)


class Critic:
    name = "critic"

    def __init__(self, weight: float, resolution: float):
        self.weight = float(weight)
        self.resolution = float(resolution)  # a raw spread this wide counts as the full [0, 1]

    def weight_in(self, ctx: Context) -> float:
        return self.weight

    def score(self, cand: Candidates, ctx: Context) -> np.ndarray:
        raise NotImplementedError


class HeadingCritic(Critic):
    """Head of (25): the angle between the rollout's heading and the bearing to the target,
    taken at the evaluation pose; toward the next key node for a rollout that reaches the target
    (Sec. 6: the heading on reaching G_i is the heading to start toward G_(i+1)); a rollout that
    reaches the final goal costs 0.
    """

    name = "heading"

    def score(self, cand: Candidates, ctx: Context) -> np.ndarray:
        at = evaluation_index(cand, ctx)
        reached = at < cand.poses.shape[1] - 1
        rows = np.arange(at.shape[0])
        p, th = cand.poses[rows, at, :2], cand.poses[rows, at, 2]
        aim = np.broadcast_to(ctx.target, p.shape).copy()
        if ctx.next_target is not None:
            aim[reached] = ctx.next_target
        err = np.abs(wrap_angle(np.arctan2(aim[:, 1] - p[:, 1], aim[:, 0] - p[:, 0]) - th))
        if ctx.next_target is None:
            err[reached] = 0.0
        elif reached.any():
            # Reaching a key node never costs more than pointing at it there: else slowing down so
            # as not to reach it (and so be judged toward the next node) wins, and the robot stalls
            # just outside the switch radius.
            q, t = p[reached], th[reached]
            at_node = np.abs(wrap_angle(np.arctan2(ctx.target[1] - q[:, 1], ctx.target[0] - q[:, 0]) - t))
            err[reached] = np.minimum(err[reached], at_node)
        return err


class ClearanceCritic(Critic):
    """Obs of (25) as a cost: how far the least clearance falls short of `cap_m`. (A square of
    this, steeper near obstacles, was tried: it made the corridor's slalom slower, not faster.)"""

    name = "clearance"

    def __init__(self, weight: float, resolution: float, cap_m: float):
        super().__init__(weight, resolution)
        self.cap_m = cap_m

    def score(self, cand: Candidates, ctx: Context) -> np.ndarray:
        return self.cap_m - np.minimum(cand.clearance, self.cap_m)


class SpeedCritic(Critic):
    """Vel of (25) as a cost: vmax − v."""

    name = "speed"

    def score(self, cand: Candidates, ctx: Context) -> np.ndarray:
        return ctx.v_max_mps - cand.v


class AdaptiveSpeedCritic(SpeedCritic):
    """Vel with the adaptive weight ξ of (29) in place of the fixed speed weight (Sec. 5.1)."""

    name = "adaptive_speed"

    def weight_in(self, ctx: Context) -> float:
        return ctx.xi


class PathOffsetCritic(Critic):
    """Mis of (30)-(32): the least distance from the rollout's predicted position (its evaluation
    pose) to the global path's nodes, the path being resampled densely so that its nodes stand for
    the polyline."""

    name = "path_offset"

    def score(self, cand: Candidates, ctx: Context) -> np.ndarray:
        if ctx.path is None:
            return np.zeros(cand.v.shape[0])
        at = evaluation_index(cand, ctx)
        return ctx.path.distance(cand.poses[np.arange(at.shape[0]), at, :2])


def evaluation_index(cand: Candidates, ctx: Context) -> np.ndarray:
    """The pose where a rollout is judged: the first within reach_radius_m of the target, else
    the last (before a contact, when it has one beyond its braking distance). A rollout that runs
    on past a key node is not blamed for where it would be after it (the controller will have
    switched to the next node by then). Computed once per step."""
    if cand.at is None:
        xy = cand.poses[..., :2]
        hit = np.hypot(xy[..., 0] - ctx.target[0], xy[..., 1] - ctx.target[1]) <= ctx.reach_radius_m
        hit[:, -1] = True
        at = np.argmax(hit, axis=1)
        cand.at = at if cand.contact is None else np.minimum(at, cand.contact)
    return cand.at


def normalise(raw: np.ndarray, mask: np.ndarray, resolution: float) -> np.ndarray:
    """Min-max over the admissible candidates, the span floored at `resolution`."""
    sel = raw[mask]
    if sel.size == 0:
        return np.zeros_like(raw)
    lo, hi = float(sel.min()), float(sel.max())
    return np.clip((raw - lo) / max(hi - lo, resolution), 0.0, None)
