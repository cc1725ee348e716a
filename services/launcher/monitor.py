"""The run's referee, pure: fed sim/status, odom, planner/status and controller/status messages,
it says how the run stands and when it is over. No zenoh, no clocks but the stamps, and the wall
time the launcher hands to check_stall.

The run ends on what sim/status reports at a stamp t (goal reached, a contact, the timeout), but
only once the odom stamped t is in (the sim publishes one at every status instant, before the
status; other keys may overtake it on the way): then
- a goal claim counts only when that ground-truth pose is within the goal tolerance of the goal,
  whatever sim/status says (a stale or foreign sim/status cannot end a run as a success);
- path_length_m is the same for the same run: the sum of the position steps between odoms in stamp
  order up to t, not of whichever odoms happened to arrive before the status.
The launcher calls `settle()` when that odom does not come within a bounded wait (a dead sim): the
claims are then judged on the latest pose.

Stall: sim time must advance. A sim/status whose stamp is later than the last one is progress,
unless its lockstep_misses grew (a tick that got no cmd_vel only advances time by timing out, so a
lockstep run whose controller is gone or stopped crawls on at one tick per timeout). When no
progress came for STALL_WALL_S of wall time, the run ends as failed with the reason: sim time not
started (no plan reached the sim), stuck at a time, or ticks unanswered.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from wolfnav.schemas.messages import odom_state, to_ns, to_sec

# Planner statuses that mean no plan can ever come for this goal.
FATAL_PLAN_STATUSES = {"start_occupied", "goal_occupied", "start_outside_map", "goal_outside_map", "unreachable",
                       "no_feasible_path"}
GOAL_EPS_M = 1e-9  # the sim and the monitor compare the same floats; this only absorbs rounding
# Wall seconds without sim-time progress before a run counts as stalled: far above a healthy
# lockstep tick (ms to the 2 s tick timeout) and a restarted controller's start-up.
STALL_WALL_S = 20.0


@dataclass
class Outcome:
    done: bool = False
    reached: bool = False
    reason: str = ""  # goal_reached | collision | timeout | planner:<status> | ...


@dataclass
class _Claim:
    """An end of the run that sim/status reported at stamp `ns`, waiting for the odom of `ns`."""

    ns: int
    reached: bool
    reason: str


@dataclass
class RunMonitor:
    goal: tuple[float, float]
    goal_tolerance_m: float
    timeout_s: float
    stop_on_collision: bool = True
    t: float = 0.0
    t_start: float | None = None  # sim time when the sim began running (first plan in lockstep)
    t_goal: float | None = None
    x: float = math.nan
    y: float = math.nan
    v: float = 0.0
    min_clearance_m: float = math.inf
    collisions: int = 0
    last_contact: str = ""
    planner_status: str = ""
    planner_reason: str = ""
    plans: int = 0
    controller_status: str = ""
    stall_wall_s: float = STALL_WALL_S
    lockstep_misses: int = 0
    progress: int = 0  # sim/status messages that moved sim time on (see the module docstring)
    _seen_progress: int = -1  # progress at the last check_stall
    _progress_wall: float = 0.0  # wall time [s] of the last check_stall that saw progress
    _misses_at_progress: int = 0
    _t_at_progress: float = 0.0
    rejected_goal_claims: int = 0  # sim/status said goal_reached while the odom there was not
    notes: list[str] = field(default_factory=list)
    outcome: Outcome = field(default_factory=Outcome)
    track: dict[int, tuple[float, float]] = field(default_factory=dict)  # odom stamp ns -> (x, y)
    claims: list[_Claim] = field(default_factory=list)
    end_ns: int | None = None  # stamp the run ended at, when a sim/status ended it
    _odom_ns: int = -1

    def handle(self, key: str, msg) -> None:
        """Dispatch one decoded message by its bus key."""
        on = {"sim/status": self.on_sim_status, "odom": self.on_odom, "planner/status": self.on_planner_status,
              "controller/status": self.on_controller_status}.get(key)
        if on is not None:
            on(msg)

    def on_odom(self, msg) -> None:
        ns = to_ns(msg.header.stamp)
        x, y, _, v, _ = odom_state(msg)
        self.track[ns] = (x, y)  # a republished copy of a stamp is the same pose
        if ns >= self._odom_ns:
            self._odom_ns = ns
            self.x, self.y, self.v = x, y, v
        self._judge_claims()

    def on_sim_status(self, msg) -> None:
        t = to_sec(msg.header.stamp)
        ns = to_ns(msg.header.stamp)
        if t > self.t and msg.lockstep_misses <= self.lockstep_misses:
            self.progress += 1
        self.lockstep_misses = max(self.lockstep_misses, msg.lockstep_misses)
        self.t = t
        if msg.running and self.t_start is None:
            self.t_start = self.t
        if msg.running:
            self.min_clearance_m = min(self.min_clearance_m, msg.clearance_m)
        if msg.collisions > self.collisions:
            self.collisions = msg.collisions
            self.last_contact = msg.last_contact
            if self.stop_on_collision:
                self._claim(ns, False, f"collision with {msg.last_contact or 'something'}")
        if msg.goal_reached:
            self._claim(ns, True, "goal_reached")
        if self.t >= self.timeout_s:
            self._claim(ns, False, f"timeout after {self.timeout_s:g} s of sim time")
        self._judge_claims()

    def on_planner_status(self, msg) -> None:
        self.planner_status, self.planner_reason = msg.status, msg.reason
        if msg.feasible:
            self.plans += 1
        elif msg.status in FATAL_PLAN_STATUSES and self.plans == 0:
            self.finish(False, f"no feasible plan: {msg.status}" + (f" ({msg.reason})" if msg.reason else ""))

    def on_controller_status(self, msg) -> None:
        self.controller_status = msg.status

    def check_stall(self, wall_s: float) -> None:
        """Called by the launcher's loop with its monotonic clock: ends a run whose sim time has
        made no progress for stall_wall_s."""
        if self.progress != self._seen_progress:
            self._seen_progress, self._progress_wall = self.progress, wall_s
            self._misses_at_progress, self._t_at_progress = self.lockstep_misses, self.t
            return
        waited = wall_s - self._progress_wall
        if waited <= self.stall_wall_s or self.outcome.done:
            return
        missed = self.lockstep_misses - self._misses_at_progress
        if self.t_start is None:
            why = (f"sim time did not start in {waited:.0f} s of wall time (no plan reached the sim; "
                   f"planner {self.planner_status or 'silent'})")
        elif missed:
            why = (f"lockstep ticks unanswered for {waited:.0f} s of wall time ({missed} missed from "
                   f"t = {self._t_at_progress:.2f} s to {self.t:.2f} s: no cmd_vel from the controller, "
                   f"last status {self.controller_status or 'none'})")
        else:
            why = f"sim time stuck at t = {self.t:.2f} s for {waited:.0f} s of wall time"
        self.finish(False, "stalled: " + why)

    def finish(self, reached: bool, reason: str) -> None:
        if not self.outcome.done:
            self.outcome = Outcome(True, reached, reason)

    # -- claims of sim/status, judged on the odom of their stamp ----------------------------

    @property
    def pending(self) -> bool:
        """A sim/status ended the run but the odom of its stamp is not in yet."""
        return bool(self.claims) and not self.outcome.done

    def settle(self) -> None:
        """Judge the waiting claims on the latest pose (the launcher waited long enough)."""
        self._judge_claims(latest_if_missing=True)

    def _claim(self, ns: int, reached: bool, reason: str) -> None:
        if not self.outcome.done and not any(c.ns == ns and c.reached == reached for c in self.claims):
            self.claims.append(_Claim(ns, reached, reason))

    def _judge_claims(self, latest_if_missing: bool = False) -> None:
        while self.claims and not self.outcome.done:
            claim = self.claims[0]
            pose = self._pose_at(claim.ns)
            if pose is None and latest_if_missing and not math.isnan(self.x):
                pose = (self.x, self.y)
            if pose is None and not latest_if_missing:
                return  # its odom is still on the way
            self.claims.pop(0)
            t = claim.ns * 1e-9
            if claim.reached:
                d = math.hypot(pose[0] - self.goal[0], pose[1] - self.goal[1]) if pose is not None else math.inf
                if not d <= self.goal_tolerance_m + GOAL_EPS_M:
                    self.rejected_goal_claims += 1
                    self.notes.append(f"sim/status said goal reached at t = {t:.2f} s, but the odom there is "
                                      f"{d:.2f} m from the goal (tolerance {self.goal_tolerance_m:g} m): ignored")
                    del self.notes[:-5]
                    continue
                self.t_goal = t
            self.end_ns = claim.ns
            self.finish(claim.reached, claim.reason)

    def _pose_at(self, ns: int) -> tuple[float, float] | None:
        """The odom position stamped ns, else the first one after it, else None."""
        if ns in self.track:
            return self.track[ns]
        if ns > self._odom_ns:
            return None
        after = [k for k in self.track if k > ns]
        return self.track[min(after)] if after else None

    # -- what it says ------------------------------------------------------------------------

    @property
    def path_length_m(self) -> float:
        """The position steps between odoms in stamp order, up to the stamp the run ended at."""
        stamps = sorted(k for k in self.track if self.end_ns is None or k <= self.end_ns)
        total = 0.0
        for a, b in zip(stamps, stamps[1:]):
            (xa, ya), (xb, yb) = self.track[a], self.track[b]
            total += math.hypot(xb - xa, yb - ya)
        return total

    @property
    def distance_to_goal_m(self) -> float:
        return math.hypot(self.goal[0] - self.x, self.goal[1] - self.y) if not math.isnan(self.x) else math.nan

    @property
    def time_s(self) -> float:
        """Sim seconds from the start of motion (the first running tick) to the goal, or to now."""
        start = self.t_start or 0.0
        end = self.t_goal if self.t_goal is not None else self.t
        return max(0.0, end - start)

    def progress_line(self) -> str:
        return (f"t={self.t:6.1f} s  to goal {self.distance_to_goal_m:5.2f} m  v={self.v:4.2f} m/s  "
                f"collisions {self.collisions}  planner {self.planner_status or '-'}  controller {self.controller_status or '-'}")

    def summary(self, log: str | None) -> dict:
        out = {
            "reached": bool(self.outcome.reached),
            "collisions": int(self.collisions),
            "time_s": round(self.time_s, 3),
            "path_length_m": round(self.path_length_m, 3),
            "min_clearance_m": (round(self.min_clearance_m, 3) if math.isfinite(self.min_clearance_m) else None),
            "log": log,
            "reason": self.outcome.reason,
        }
        if self.rejected_goal_claims:
            out["rejected_goal_claims"] = self.rejected_goal_claims
            out["notes"] = list(self.notes)
        return out
