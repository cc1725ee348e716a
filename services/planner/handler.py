"""The planner service's logic: decoded messages in, messages to publish out (no zenoh).

    h = PlannerHandler(get_planner("gsgwo", robot_radius_m=0.2), seed=0)
    for key, msg in h.handle("goal_pose", goal_msg):   # or "map", "odom", "controller/status"
        publisher[key].put(msg)

When it plans (always from the latest odom pose, never without one):
- a new goal or a new map, as soon as map, goal and pose are all there;
- `controller/status` with replan_requested, or the robot more than `stray_m` from the current
  plan: only when `replan_interval_s` of odom stamps have passed since the last attempt of any kind
  (a request right after a new plan is about the old one; a failing replan is not retried at 50 Hz).

A feasible result publishes `plan` (the post-processed path, frame odom, stamp = the odom stamp it
planned from), `planner/status` (ok) and a rosout line. An infeasible one publishes only
`planner/status` with the reason and a rosout warning; the old plan stays. Attempt i (counted from
0 over the handler's life) uses seed `plan_seed(seed, i)`, so the same message sequence gives the
same plans.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from schemas import messages as m
from schemas.codec import msg_class
from services.mapgrid import Grid
from services.planner.core import PlanResult, SwarmPlanner

PlannerStatus = msg_class("wolfnav_msgs/msg/PlannerStatus")

REPLAN_INTERVAL_S = 2.0  # least odom-stamp time between two replans that the planner starts itself
STRAY_M = 1.5  # the robot is this far from every segment of the plan: replan from where it is

Outgoing = list[tuple[str, Any]]


def plan_seed(seed: int, attempt: int) -> int:
    """The optimizer seed of plan attempt `attempt`: independent streams from one --seed."""
    return int(np.random.SeedSequence((int(seed), int(attempt))).generate_state(1, np.uint32)[0])


def distance_to_polyline(p, points: np.ndarray) -> float:
    """Least distance (m) from point p to the polyline through `points` (n, 2)."""
    P = np.asarray(points, dtype=float).reshape(-1, 2)
    q = np.asarray(p, dtype=float)
    if len(P) == 1:
        return float(np.hypot(*(q - P[0])))
    a, d = P[:-1], np.diff(P, axis=0)
    den = np.maximum((d * d).sum(axis=1), 1e-18)
    t = np.clip(((q - a) * d).sum(axis=1) / den, 0.0, 1.0)
    return float(np.min(np.hypot(*(a + t[:, None] * d - q).T)))


class PlannerHandler:
    """State of one planner service; `handle(key, msg)` returns [(key, msg), ...] to publish."""

    def __init__(self, planner: SwarmPlanner, seed: int = 0, name: str = "planner",
                 replan_interval_s: float = REPLAN_INTERVAL_S, stray_m: float = STRAY_M):
        self.planner = planner
        self.seed = seed
        self.name = name
        self.replan_interval_s = replan_interval_s
        self.stray_m = stray_m
        self.grid: Grid | None = None
        self.goal: tuple[float, float] | None = None
        self.odom = None  # the latest Odometry
        self.plan_xy: np.ndarray | None = None  # the last published path
        self.plan_id = 0  # published plans
        self.attempts = 0  # create_plan calls (the seed index)
        self.last_result: PlanResult | None = None
        self._pending = False  # a new goal or map is waiting for the missing input
        self._last_plan_s = -math.inf  # odom stamp of the last attempt (rate limit of the replans)
        self._map_sig = None
        self._goal_sig = None

    # -- dispatch ---------------------------------------------------------------------------

    def handle(self, key: str, msg) -> Outgoing:
        on = {"map": self.on_map, "odom": self.on_odom, "goal_pose": self.on_goal,
              "controller/status": self.on_controller_status}.get(key)
        return on(msg) if on is not None else []

    def on_map(self, msg) -> Outgoing:
        data, res, origin = m.grid_arrays(msg)
        sig = (m.to_ns(msg.header.stamp), data.shape, res, origin, data.tobytes())
        if sig == self._map_sig:  # the same map again (late-joiner cache and live copy)
            return []
        self._map_sig = sig
        self.grid = Grid(data.copy(), res, origin)
        return self._trigger("new map")

    def on_goal(self, msg) -> Outgoing:
        x, y, _ = m.pose_xyyaw(msg)
        sig = (m.to_ns(msg.header.stamp), x, y)
        if sig == self._goal_sig:
            return []
        self._goal_sig = sig
        self.goal = (float(x), float(y))
        return self._trigger("new goal")

    def on_odom(self, msg) -> Outgoing:
        self.odom = msg
        if self._pending:
            return self._trigger("pose now known")
        if self.plan_xy is not None and self.goal is not None:
            x, y = msg.pose.pose.position.x, msg.pose.pose.position.y
            off = distance_to_polyline((x, y), self.plan_xy)
            if off > self.stray_m:
                return self._auto_replan(f"robot {off:.2f} m off the plan (> {self.stray_m} m)")
        return []

    def on_controller_status(self, msg) -> Outgoing:
        if not msg.replan_requested:
            return []
        return self._auto_replan(f"controller asked ({msg.status}: {msg.reason})")

    # -- planning ---------------------------------------------------------------------------

    def _auto_replan(self, why: str) -> Outgoing:
        if self.odom is None or self.goal is None or self.grid is None:
            return []
        since = m.to_sec(self.odom.header.stamp) - self._last_plan_s
        if 0.0 <= since < self.replan_interval_s:  # negative: time went back (a new run), allow
            return []
        return self._plan(why)

    def _trigger(self, why: str) -> Outgoing:
        """A new goal or map: plan now if everything is there, else say what is missing."""
        if self.goal is None:
            self._pending = False
            return []
        if self.grid is None or self.odom is None:
            self._pending = True
            missing = "no_map" if self.grid is None else "no_pose"
            text = "no map yet" if self.grid is None else "no odometry yet"
            return [self._status(missing, text + ": will plan when it arrives")]
        self._pending = False
        return self._plan(why)

    def _plan(self, why: str) -> Outgoing:
        x, y, _, _, _ = m.odom_state(self.odom)
        stamp = self.odom.header.stamp
        seed = plan_seed(self.seed, self.attempts)
        self.attempts += 1
        self._last_plan_s = m.to_sec(stamp)
        result = self.planner.create_plan(self.grid, (x, y), self.goal, seed)
        self.last_result = result
        t = m.to_sec(stamp)
        where = f"from ({x:.2f}, {y:.2f}) to ({self.goal[0]:.2f}, {self.goal[1]:.2f})"
        if not result.feasible:
            text = f"{self.planner.name}: no plan {where} ({why}): {result.reason}, seed {seed}, {result.time_ms:.0f} ms"
            return [self._status(result.reason, text, result), ("rosout", m.log(t, self.name, text, level=30))]
        self.plan_id += 1
        self.plan_xy = np.asarray(result.path(), dtype=float)
        plan = m.path(0.0, self.plan_xy, "odom")
        _restamp(plan, stamp)
        text = (f"{self.planner.name}: plan {self.plan_id} {where} ({why}): {result.post_length_m:.2f} m, "
                f"{len(self.plan_xy)} nodes, seed {seed}, {result.time_ms:.0f} ms")
        return [("plan", plan), self._status("ok", text, result), ("rosout", m.log(t, self.name, text))]

    def _status(self, status: str, reason: str, result: PlanResult | None = None) -> tuple[str, Any]:
        stamp = self.odom.header.stamp if self.odom is not None else m.to_time(0.0)
        ok = result is not None and result.feasible
        msg = PlannerStatus(
            header=m.Header(stamp=_copy_time(stamp), frame_id="odom"),
            planner=self.planner.name, status=status, reason=reason, feasible=ok, plan_id=self.plan_id,
            length_m=_finite(result.post_length_m if ok else math.nan),
            fitness=_finite(result.fitness if result is not None else math.nan),
            time_ms=_finite(result.time_ms if result is not None else 0.0),
        )
        return "planner/status", msg


def _finite(x: float) -> float:
    """Status floats must be finite on the wire (the codec drops NaN/inf); 0 stands for none."""
    return float(x) if math.isfinite(x) else 0.0


def _copy_time(t):
    return m.Time(sec=int(t.sec), nanosec=int(t.nanosec))


def _restamp(path_msg, stamp) -> None:
    """Give a Path and its poses exactly this stamp (no float round trip)."""
    path_msg.header.stamp = _copy_time(stamp)
    for p in path_msg.poses:
        p.header.stamp = _copy_time(stamp)
