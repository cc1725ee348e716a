"""The controller service's logic: decoded messages in, messages to publish out (no zenoh).

    h = ControllerHandler(make_controller("idwa", config))
    h.handle("odom", odom)          # buffered by stamp; nothing to publish
    h.handle("plan", path)          # and "goal_pose": kept; nothing to publish
    for key, msg in h.handle("scan", scan):   # one control step per scan
        publisher[key].put(msg)     # cmd_vel, local_plan, controller/status

Each scan is answered with exactly one cmd_vel whose header stamp is the scan's stamp, copied
(not rebuilt from a float). The step's pose is the odom with the same stamp when buffered (the sim
publishes odom(t) just before scan(t)), else the latest odom. Inputs that cannot be trusted give
v = ω = 0 and say why in controller/status, without calling the core:

| case | status |
|---|---|
| no odom yet, odom stamp more than stale_after_s (0.5 s) off the scan, a scan without beams | stale_input |
| no goal_pose | no_goal |
| idwa without a plan, or with a plan that does not end at goal_pose (waiting for the new one) | no_plan |

dwa never reads `plan`. Everything else is the core's answer (ok, goal_reached with zero,
no_admissible and stuck braking, recovering rotating). Nothing here reads a clock: the same
message sequence gives bit-identical outputs.

Lockstep (`lockstep=True`, the replan handshake): a step whose status carries replan_requested
returns controller/status and local_plan only and holds its cmd_vel; `awaiting_replan` then holds
the scan's stamp t. The planner answers every request with a planner/status stamped t; the held
cmd_vel comes out of `handle` once that status is there and, when it is `ok`, a plan stamped >= t
too (so the next scan steers by the new plan), or out of `replan_timeout()` when the node gives up
waiting. With lockstep the handler also asks for the replan when the robot is more than `stray_m`
off the plan (the lockstep planner does not watch that itself). Two more lockstep rules keep the
first tick deterministic (the sim republishes scan(0) until the first plan, then opens tick 0,
and any cmd_vel stamped 0 closes it): a scan that finds no plan or no goal is held
(`waiting_plan`) and stepped as soon as they arrive (`plan_timeout()` answers it with no_plan
when the node gives up), and a scan with the stamp of the last computed step gets that same
answer again without a second core step. A scan is held only while a plan is on its way
(`plan_expected`: before the first plan, and after a goal_pose that moved the goal); a planner
failure status or one timeout ends that, and until the next plan or new goal every scan is
answered at once with the no_plan zero, so a goal the planner cannot serve never holds lockstep
time (issue 18 item 3). `plan_expected_first` tells the node which bound applies: the first plan
may take long (the sim is not running yet), a later one must come within the sim's tick timeout.
Without lockstep nothing is held.
"""
from __future__ import annotations

import math
from collections import OrderedDict
from typing import Any

import numpy as np

from wolfnav.schemas import messages as m
from wolfnav.schemas.codec import msg_class
from wolfnav.controller import density
from wolfnav.controller.core import Controller, Input, Output, Scan, Status
from wolfnav.replan import STRAY_M
from wolfnav.world.geometry import distance_to_polyline

ControllerStatus = msg_class("wolfnav_msgs/msg/ControllerStatus")

ODOM_BUFFER = 64  # odoms kept by stamp: 1.3 s at 50 Hz, far more than a scan period
PLAN_GOAL_TOLERANCE_M = 1e-3  # a plan "ends at the goal" when its last node is this close to it
NOT_COMPUTED = -1.0  # xi and min_obs_m when the step did not compute them (the wire takes no NaN/inf)
# planner/status values after which a plan still comes for the same goal (the rest are failures)
PLAN_COMING_STATUSES = {"ok", "no_map", "no_pose", "declined"}

Outgoing = list[tuple[str, Any]]


class ControllerHandler:
    """State of one controller service; `handle(key, msg)` returns [(key, msg), ...] to publish."""

    def __init__(self, controller: Controller, odom_buffer: int = ODOM_BUFFER, lockstep: bool = False,
                 stray_m: float = STRAY_M):
        self.controller = controller
        self.lockstep = lockstep
        self.stray_m = stray_m
        self.awaiting_replan = None  # lockstep: stamp (Time) of the scan whose cmd_vel is held
        self._held = None  # that cmd_vel
        self._answer = None  # the planner/status answering it, once here
        self._plan_ns = -1  # header stamp of the last plan received
        self.waiting_plan = None  # lockstep: the scan held until plan and goal are in
        self.plan_expected = True  # lockstep: a plan is on its way, so a scan without one may wait
        self._plans = 0  # plans received
        self._answered: tuple[int, Outgoing] | None = None  # lockstep: (stamp ns, answer) of the last step
        self.config = controller.config
        self.odoms: OrderedDict[int, Any] = OrderedDict()  # stamp ns -> Odometry, arrival order
        self.odom_buffer = odom_buffer
        self.latest_odom = None
        self.goal: tuple[float, float] | None = None
        self.plan_xy: np.ndarray | None = None
        self.last_output: Output | None = None
        self._last_scan_ns: int | None = None

    # -- dispatch ---------------------------------------------------------------------------

    def handle(self, key: str, msg) -> Outgoing:
        if key == "scan":
            return self.on_scan(msg)
        if key == "planner/status":
            return self.on_planner_status(msg)
        on = {"odom": self.on_odom, "plan": self.on_plan, "goal_pose": self.on_goal}.get(key)
        if on is not None:
            on(msg)
        out = self._release_if_answered() if key == "plan" else []
        if key in ("plan", "goal_pose") and self.waiting_plan is not None:
            held, self.waiting_plan = self.waiting_plan, None
            out += self._step(held)  # held again if still not enough
        return out

    def on_odom(self, msg) -> None:
        ns = m.to_ns(msg.header.stamp)
        self.odoms[ns] = msg
        self.odoms.move_to_end(ns)
        while len(self.odoms) > self.odom_buffer:
            self.odoms.popitem(last=False)
        self.latest_odom = msg

    def on_plan(self, msg) -> None:
        xy = m.path_xy(msg)
        self.plan_xy = xy if len(xy) >= 2 else None  # a one-point path is no route
        self._plan_ns = m.to_ns(msg.header.stamp)
        self._plans += 1
        self.plan_expected = True  # the held scan, if any, is stepped on it (handle) or held again

    def on_planner_status(self, msg) -> Outgoing:
        """The planner's answer to a replan request: releases the held cmd_vel when it is the one.
        A failure (goal_occupied, unreachable, ...) means no plan is coming: a held scan is answered."""
        if self.awaiting_replan is not None and m.to_ns(msg.header.stamp) == m.to_ns(self.awaiting_replan):
            self._answer = msg
        out = self._release_if_answered()
        if msg.status not in PLAN_COMING_STATUSES:
            self.plan_expected = False
            out += self.plan_timeout()
        return out

    @property
    def plan_expected_first(self) -> bool:
        """Whether the plan awaited is the run's first (lockstep time has not started)."""
        return self._plans == 0

    def plan_timeout(self) -> Outgoing:
        """The node waited long enough for a plan: answer the held scan as without lockstep."""
        if self.waiting_plan is None:
            return []
        held, self.waiting_plan = self.waiting_plan, None
        self.plan_expected = False  # not again until a new goal or plan: each scan answered at once
        return self._step(held, hold=False)

    def replan_timeout(self) -> Outgoing:
        """The node waited long enough: publish the held cmd_vel anyway, and say so on rosout."""
        if self.awaiting_replan is None:
            return []
        t = m.to_sec(self.awaiting_replan)
        got = "no planner/status" if self._answer is None else "status ok but no new plan"
        text = f"lockstep: {got} for the replan request at t = {t:.2f} s; going on with the old plan"
        return self._release() + [("rosout", m.log(t, "controller", text, level=30))]

    def _release_if_answered(self) -> Outgoing:
        a = self._answer
        if self.awaiting_replan is None or a is None:
            return []
        if a.status == "ok" and self._plan_ns < m.to_ns(self.awaiting_replan):
            return []  # the status overtook its plan: wait for the plan too
        return self._release()

    def _release(self) -> Outgoing:
        held = self._held
        self.awaiting_replan = self._held = self._answer = None
        return [("cmd_vel", held)]

    def on_goal(self, msg) -> None:
        x, y, _ = m.pose_xyyaw(msg)
        goal = (float(x), float(y))
        if goal != self.goal:
            self.plan_expected = True  # the planner answers a new goal with a plan or a failure
        self.goal = goal

    def has_odom_at(self, stamp) -> bool:
        """Whether the odom of exactly this stamp (a builtin_interfaces/Time) is buffered."""
        return m.to_ns(stamp) in self.odoms

    # -- one control step -------------------------------------------------------------------

    def on_scan(self, msg) -> Outgoing:
        late = self._release() if self.awaiting_replan is not None else []  # a node that did not wait
        late += self.plan_timeout()
        return late + self._step(msg)

    def _step(self, msg, hold: bool = True) -> Outgoing:
        stamp = msg.header.stamp
        ns = m.to_ns(stamp)
        if self._last_scan_ns is not None and ns < self._last_scan_ns:
            self.controller.reset()  # time went back: a new run; forget progress and local goals
            self._answered = None
        self._last_scan_ns = ns
        if self.lockstep and self._answered is not None and self._answered[0] == ns:
            return list(self._answered[1])  # the same scan again (t = 0 republished): the same answer
        odom = self.odoms.get(ns, self.latest_odom)
        why = self._refuse(msg, odom)
        if why and hold and self.lockstep and self.plan_expected and why[0] in (Status.NO_PLAN.value, "no_goal"):
            self.waiting_plan = msg  # lockstep time starts with the first plan: it is on its way
            return []
        if why:
            status, reason = why
            pose = m.odom_state(odom)[:3] if odom is not None else None
            return self._publish(stamp, status, 0.0, 0.0, reason, _still(pose))
        x, y, th, v, w = m.odom_state(odom)
        t = m.to_sec(stamp)
        path = self.plan_xy if self.controller.follows_path else None
        inp = Input(t, (x, y, th), (v, w), Scan.from_msg(msg, t), self.goal, path,
                    odom_stamp_s=m.to_sec(odom.header.stamp))
        out = self.controller.step(inp)
        self.last_output = out
        v_cmd, w_cmd = (0.0, 0.0) if out.status in (Status.STALE_INPUT, Status.NO_PLAN) else (out.v, out.w)
        replan, reason = out.replan_requested, out.reason
        if self.lockstep and path is not None and not replan:
            off = distance_to_polyline((x, y), path)
            if off > self.stray_m:
                replan, reason = True, f"{reason}; {off:.2f} m off the plan (> {self.stray_m:g} m)"
        msgs = self._publish(stamp, out.status.value, v_cmd, w_cmd, reason, out.trajectory, out,
                             self._min_obs(inp.scan), replan)
        if not (self.lockstep and replan):
            if self.lockstep:
                self._answered = (ns, msgs)
            return msgs
        # the handshake: status (the request) out now, cmd_vel once the planner has answered it
        held = dict(msgs)
        self.awaiting_replan, self._held, self._answer = stamp, held["cmd_vel"], None
        return [("controller/status", held["controller/status"]), ("local_plan", held["local_plan"])]

    def _refuse(self, scan, odom) -> tuple[str, str] | None:
        """(status, reason) when the inputs do not allow a control step, else None."""
        lim = self.config.stale_after_s
        if odom is None:
            return Status.STALE_INPUT.value, "no odometry yet"
        off = m.to_sec(scan.header.stamp) - m.to_sec(odom.header.stamp)
        if abs(off) > lim:
            return Status.STALE_INPUT.value, f"odometry is {off:+.3f} s off the scan (limit {lim} s)"
        if len(scan.ranges) == 0 or not (scan.angle_increment != 0.0 and scan.range_max > 0.0):
            return Status.STALE_INPUT.value, "invalid scan (no beams, zero increment or range_max <= 0)"
        if self.goal is None:
            return "no_goal", "no goal_pose yet"
        if self.controller.follows_path:
            if self.plan_xy is None:
                return Status.NO_PLAN.value, "no global plan yet"
            gap = math.hypot(*(self.plan_xy[-1] - np.asarray(self.goal)))
            if gap > PLAN_GOAL_TOLERANCE_M:
                return Status.NO_PLAN.value, f"the plan ends {gap:.2f} m from goal_pose: waiting for a new plan"
        return None

    def _min_obs(self, scan: Scan) -> float:
        """(27) for the status message (the core uses it inside ξ but does not return it)."""
        c = self.config
        ret = density.returns_from_scan(scan.ranges, scan.angle_min, scan.angle_increment,
                                        scan.range_min, scan.range_max)
        d = density.dense_min_obs(ret, c.robot_radius_m, c.inflation_m, c.dense_gap_factor,
                                  c.cluster_join_m, c.dense_sector_rad)
        return d if math.isfinite(d) else NOT_COMPUTED

    # -- messages ---------------------------------------------------------------------------

    def _publish(self, stamp, status: str, v: float, w: float, reason: str, trajectory: np.ndarray,
                 out: Output | None = None, min_obs: float = NOT_COMPUTED, replan: bool = False) -> Outgoing:
        cmd = m.TwistStamped(header=_header(stamp, "base_link"),
                             twist=m.Twist(linear=m.Vector3(x=float(v), y=0.0, z=0.0),
                                           angular=m.Vector3(x=0.0, y=0.0, z=float(w))))
        local = m.Path(header=_header(stamp, "odom"),
                       poses=[m.PoseStamped(header=_header(stamp, "odom"), pose=m.pose(px, py, pth))
                              for px, py, pth in np.asarray(trajectory, dtype=float).reshape(-1, 3)])
        cand = out.candidates if out is not None else None
        critics = out.critics if out is not None else {}
        st = ControllerStatus(
            header=_header(stamp, "base_link"), controller=self.controller.name, status=status, reason=reason,
            v=float(v), w=float(w), local_goal_index=self._local_goal_index(out),
            replan_requested=bool(replan),
            candidates=0 if cand is None else int(cand.v.size),
            admissible=0 if cand is None else int(np.count_nonzero(cand.admissible)),
            xi=NOT_COMPUTED if out is None or out.xi is None else float(out.xi),
            min_obs_m=float(min_obs),
            critic_names=list(critics),
            critic_scores=np.array([s.weighted for s in critics.values()], dtype=np.float64),
        )
        return [("cmd_vel", cmd), ("local_plan", local), ("controller/status", st)]

    def _local_goal_index(self, out: Output | None) -> int:
        """Index of the current local goal among the plan's key nodes (0 when none applies)."""
        if out is None or out.local_goal is None or self.plan_xy is None or not self.controller.follows_path:
            return 0
        hit = np.flatnonzero(np.all(self.plan_xy == np.asarray(out.local_goal), axis=1))
        return int(hit[0]) if hit.size else 0


def _header(stamp, frame_id: str):
    """A Header with exactly this stamp (copied field by field, no float round trip)."""
    return m.Header(stamp=m.Time(sec=int(stamp.sec), nanosec=int(stamp.nanosec)), frame_id=frame_id)


def _still(pose) -> np.ndarray:
    """The 'trajectory' of a robot told to stand: its pose, or nothing when the pose is unknown."""
    return np.zeros((0, 3)) if pose is None else np.array([pose], dtype=float)
