"""The planner service's logic: decoded messages in, messages to publish out (no zenoh).

    h = PlannerHandler(get_planner("gsgwo", robot_radius_m=0.2), seed=0)
    for key, msg in h.handle("goal_pose", goal_msg):   # or "map", "odom", "controller/status"
        publisher[key].put(msg)

When it plans (never without a pose):
- a new goal or a new map, as soon as map, goal and pose are all there (from the latest odom);
- `controller/status` with replan_requested at stamp t: from the odom stamped t (odoms are kept
  by stamp; a request that comes before its odom waits for it, one whose odom is gone uses the
  latest). Every request is answered by one `planner/status` stamped t: ok, the failure reason,
  `declined` (rate limited, or no goal/map/pose yet). A lockstep controller waits for that answer.
- the robot more than `stray_m` from the current plan (not with `lockstep=True`: there the
  controller watches the distance and asks, so the replan goes through the same handshake).
Replans only when `replan_interval_s` of stamps have passed since the last attempt of any kind
(a request right after a new plan is about the old one; a failing replan is not retried at 50 Hz).

A pose closer than the inflation radius to an obstacle (a stuck robot hugging it) does not fail
with start_occupied: the plan starts at the nearest free point within `nudge_m` (`nudge_start`)
and the published path begins with the pose itself.

A feasible result publishes `plan` (the post-processed path, frame odom, stamp = the odom stamp it
planned from), `planner/status` (ok) and a rosout line. An infeasible one publishes only
`planner/status` with the reason and a rosout warning; the old plan stays. Attempt i (counted from
0 over the handler's life) uses seed `plan_seed(seed, i)`, so the same message sequence gives the
same plans.
"""
from __future__ import annotations

import math
from collections import OrderedDict
from typing import Any

import numpy as np

from wolfnav.schemas import messages as m
from wolfnav.schemas.codec import msg_class
from wolfnav.mapgrid import Grid
from wolfnav.planner.core import PlanResult, SwarmPlanner, check_endpoints
from wolfnav.planner.pathcost import clearance_field, free_labels
from wolfnav.replan import STRAY_M
from wolfnav.world.geometry import distance_to_polyline, polyline_length

PlannerStatus = msg_class("wolfnav_msgs/msg/PlannerStatus")

REPLAN_INTERVAL_S = 2.0  # least odom-stamp time between two replans that the planner starts itself
ODOM_BUFFER = 128  # odoms kept by stamp: 2.5 s at 50 Hz, far more than a request's delay
NUDGE_M = 0.5  # a start inside the inflation moves at most this far to a free point
MAX_PENDING = 16  # replan requests waiting for their odom (the sim publishes it first: rarely > 1)

Outgoing = list[tuple[str, Any]]


def plan_seed(seed: int, attempt: int) -> int:
    """The optimizer seed of plan attempt `attempt`: independent streams from one --seed."""
    return int(np.random.SeedSequence((int(seed), int(attempt))).generate_state(1, np.uint32)[0])


def nudge_start(grid: Grid, xy, goal, inflation_m: float, reach_m: float = NUDGE_M):
    """The nearest free start for a pose inside the inflated obstacles, or None within reach_m.

    Free: a cell center with clearance >= inflation_m + half a cell (so that the optimizer's first
    segment has room to leave), in the goal's free component when the goal is free. Of those within
    reach_m, the nearest (ties: lowest row, then column) whose straight segment from the pose never
    comes closer to an obstacle than the pose itself already is (less one cell for the grid steps).
    """
    cf = clearance_field(grid)
    res = float(grid.resolution_m)
    px, py = float(xy[0]), float(xy[1])
    xs, ys = grid.cell_centers()
    cols = np.flatnonzero(np.abs(xs - px) <= reach_m)
    rows = np.flatnonzero(np.abs(ys - py) <= reach_m)
    if cols.size == 0 or rows.size == 0:
        return None
    rr, cc = np.meshgrid(rows, cols, indexing="ij")
    rr, cc = rr.ravel(), cc.ravel()
    dist = np.hypot(xs[cc] - px, ys[rr] - py)
    ok = (dist <= reach_m) & (cf.clearance_m[rr, cc] >= inflation_m + 0.5 * res)
    labels = free_labels(grid, inflation_m)
    (gr, gc), = grid.world_to_cell(np.array([goal], dtype=float))
    if 0 <= gr < grid.height and 0 <= gc < grid.width and labels[gr, gc] > 0:
        ok &= labels[rr, cc] == labels[gr, gc]
    idx = np.flatnonzero(ok)
    idx = idx[np.lexsort((cc[idx], rr[idx], dist[idx]))]
    here = float(cf.lookup(np.array([px]), np.array([py]))[0])
    floor = min(here, inflation_m) - res
    for i in idx[:256]:
        qx, qy = float(xs[cc[i]]), float(ys[rr[i]])
        n = max(2, int(math.ceil(dist[i] / (0.5 * res))) + 1)
        s = np.linspace(0.0, 1.0, n)
        if cf.lookup(px + s * (qx - px), py + s * (qy - py)).min() >= floor:
            return qx, qy
    return None


class PlannerHandler:
    """State of one planner service; `handle(key, msg)` returns [(key, msg), ...] to publish.

    lockstep: no replans of its own when the robot strays (the lockstep controller asks instead,
    so that every replan is a request the controller waits for)."""

    def __init__(self, planner: SwarmPlanner, seed: int = 0, name: str = "planner",
                 replan_interval_s: float = REPLAN_INTERVAL_S, stray_m: float = STRAY_M,
                 lockstep: bool = False, nudge_m: float = NUDGE_M, odom_buffer: int = ODOM_BUFFER):
        self.planner = planner
        self.seed = seed
        self.name = name
        self.replan_interval_s = replan_interval_s
        self.stray_m = stray_m
        self.lockstep = lockstep
        self.nudge_m = nudge_m
        self.grid: Grid | None = None
        self.goal: tuple[float, float] | None = None
        self.odom = None  # the latest Odometry
        self.odoms: OrderedDict[int, Any] = OrderedDict()  # stamp ns -> Odometry, arrival order
        self.odom_buffer = odom_buffer
        self.requests: list[tuple[Any, str]] = []  # (stamp, why) of requests waiting for their odom
        self.plan_xy: np.ndarray | None = None  # the last published path
        self.plan_id = 0  # published plans
        self.attempts = 0  # create_plan calls (the seed index)
        self.last_result: PlanResult | None = None
        self._pending = False  # a new goal or map is waiting for the missing input
        self._last_plan_s = -math.inf  # stamp of the last attempt (rate limit of the replans)
        self._map_sig = None
        self._goal_sig = None

    # -- dispatch ---------------------------------------------------------------------------

    def handle(self, key: str, msg) -> Outgoing:
        on = {"map": self.on_map, "odom": self.on_odom, "goal_pose": self.on_goal,
              "controller/status": self.on_controller_status}.get(key)
        return on(msg) if on is not None else []

    @property
    def waiting_for_map(self) -> bool:
        """A goal is in and no map: the map's one latched sample has not arrived (the node asks again)."""
        return self.goal is not None and self.grid is None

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
        ns = m.to_ns(msg.header.stamp)
        out: Outgoing = []
        if self.odoms and ns < next(reversed(self.odoms)):  # time went back: a new run
            self.odoms.clear()  # old stamps would pair with the new run's requests
            out += [self._status("declined", f"time went back ({why})", stamp=st) for st, why in self.requests]
            self.requests.clear()
        self.odoms[ns] = msg
        self.odoms.move_to_end(ns)
        while len(self.odoms) > self.odom_buffer:
            self.odoms.popitem(last=False)
        self.odom = msg
        while self.requests and m.to_ns(self.requests[0][0]) <= ns:
            stamp, why = self.requests.pop(0)
            out += self._answer(stamp, why)
        if self._pending:
            # the pose completes the inputs only once a map is in; until then the no_map status
            # already said what is missing (repeating it at odom rate would flood a latched key)
            return out + (self._trigger("pose now known") if self.grid is not None else [])
        if not self.lockstep and self.plan_xy is not None and self.goal is not None and not out:
            x, y = msg.pose.pose.position.x, msg.pose.pose.position.y
            off = distance_to_polyline((x, y), self.plan_xy)
            if off > self.stray_m:
                return self._auto_replan(f"robot {off:.2f} m off the plan (> {self.stray_m} m)")
        return out

    def on_controller_status(self, msg) -> Outgoing:
        if not msg.replan_requested:
            return []
        stamp, why = msg.header.stamp, f"controller asked ({msg.status}: {msg.reason})"
        ns = m.to_ns(stamp)
        if ns in self.odoms or self.odom is None or m.to_ns(self.odom.header.stamp) > ns:
            return self._answer(stamp, why)
        self.requests.append((stamp, why))  # its odom is still on the way
        out: Outgoing = []
        while len(self.requests) > MAX_PENDING:  # odoms stopped coming: answer from the latest
            out += self._answer(*self.requests.pop(0))
        return out

    # -- planning ---------------------------------------------------------------------------

    def _answer(self, stamp, why: str) -> Outgoing:
        """The answer to a replan request stamped `stamp`: always a planner/status with that stamp."""
        if self.goal is None or self.grid is None or self.odom is None:
            missing = "no goal" if self.goal is None else "no map" if self.grid is None else "no odometry"
            return [self._status("declined", f"{missing} yet ({why})", stamp=stamp)]
        since = m.to_sec(stamp) - self._last_plan_s
        if 0.0 <= since < self.replan_interval_s:  # negative: time went back (a new run), allow
            return [self._status("declined", f"rate limited: last attempt {since:.2f} s ago "
                                             f"(< {self.replan_interval_s:g} s) ({why})", stamp=stamp)]
        return self._plan(why, self.odoms.get(m.to_ns(stamp), self.odom), stamp)

    def _auto_replan(self, why: str) -> Outgoing:
        if self.odom is None or self.goal is None or self.grid is None:
            return []
        since = m.to_sec(self.odom.header.stamp) - self._last_plan_s
        if 0.0 <= since < self.replan_interval_s:  # negative: time went back (a new run), allow
            return []
        return self._plan(why, self.odom)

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
        return self._plan(why, self.odom)

    def _plan(self, why: str, odom, answer_stamp=None) -> Outgoing:
        """Plan from `odom`'s pose; the plan carries odom's stamp, the status `answer_stamp`
        (the request's) when given, else odom's too."""
        x, y, _, _, _ = m.odom_state(odom)
        stamp = odom.header.stamp
        answer = stamp if answer_stamp is None else answer_stamp
        seed = plan_seed(self.seed, self.attempts)
        self.attempts += 1
        self._last_plan_s = m.to_sec(answer)
        start, nudged = (x, y), ""
        inflation = self.planner.clearance_m  # the lethal radius for gsgwo-guided, r + margin for the others
        if check_endpoints(self.grid, start, self.goal, inflation) == "start_occupied":
            free = nudge_start(self.grid, start, self.goal, inflation, self.nudge_m)
            if free is None:
                nudged = f", no free start within {self.nudge_m:g} m"
            else:
                start = free
                nudged = (f", start moved {math.hypot(free[0] - x, free[1] - y):.2f} m to "
                          f"({free[0]:.2f}, {free[1]:.2f}) out of the {inflation:.2f} m inflation")
        result = self.planner.create_plan(self.grid, start, self.goal, seed)
        self.last_result = result
        t = m.to_sec(stamp)
        where = f"from ({x:.2f}, {y:.2f}) to ({self.goal[0]:.2f}, {self.goal[1]:.2f})"
        if not result.feasible:
            text = (f"{self.planner.name}: no plan {where} ({why}): {result.reason}{nudged}, seed {seed}, "
                    f"{result.time_ms:.0f} ms")
            return [self._status(result.reason, text, result, answer), ("rosout", m.log(t, self.name, text, level=30))]
        self.plan_id += 1
        xy = np.asarray(result.path(), dtype=float)
        if start != (x, y):
            xy = np.vstack([[x, y], xy])  # the robot drives out of the inflation to the free start
        self.plan_xy = xy
        length = polyline_length(xy)
        plan = m.path(0.0, self.plan_xy, "odom")
        _restamp(plan, stamp)
        text = (f"{self.planner.name}: plan {self.plan_id} {where} ({why}): {length:.2f} m, "
                f"{len(self.plan_xy)} nodes{nudged}, seed {seed}, {result.time_ms:.0f} ms")
        return [("plan", plan), self._status("ok", text, result, answer, length),
                ("rosout", m.log(t, self.name, text))]

    def _status(self, status: str, reason: str, result: PlanResult | None = None, stamp=None,
                length_m: float | None = None) -> tuple[str, Any]:
        if stamp is None:
            stamp = self.odom.header.stamp if self.odom is not None else m.to_time(0.0)
        ok = result is not None and result.feasible
        if length_m is None:
            length_m = result.post_length_m if ok else math.nan
        msg = PlannerStatus(
            header=m.Header(stamp=_copy_time(stamp), frame_id="odom"),
            planner=self.planner.name, status=status, reason=reason, feasible=ok, plan_id=self.plan_id,
            length_m=_finite(length_m),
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
