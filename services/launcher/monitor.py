"""The run's referee, pure: fed sim/status, odom, planner/status and controller/status messages,
it says how the run stands and when it is over. No zenoh, no clocks but the stamps, and the wall
time the launcher hands to check_stall.

Stall: sim time must advance. A sim/status whose stamp is later than the last one is progress,
unless its lockstep_misses grew (a tick that got no cmd_vel only advances time by timing out, so a
lockstep run whose controller is gone or stopped crawls on at one tick per timeout). When no
progress came for STALL_WALL_S of wall time, the run ends as failed with the reason: sim time not
started (no plan reached the sim), stuck at a time, or ticks unanswered.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from wolfnav.schemas.messages import odom_state, to_sec

# Planner statuses that mean no plan can ever come for this goal.
FATAL_PLAN_STATUSES = {"start_occupied", "goal_occupied", "unreachable", "no_feasible_path"}
# Wall seconds without sim-time progress before a run counts as stalled: far above a healthy
# lockstep tick (ms to the 2 s tick timeout) and a restarted controller's start-up.
STALL_WALL_S = 20.0


@dataclass
class Outcome:
    done: bool = False
    reached: bool = False
    reason: str = ""  # goal_reached | collision | timeout | planner:<status> | ...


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
    path_length_m: float = 0.0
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
    outcome: Outcome = field(default_factory=Outcome)
    _seen_progress: int = -1  # progress at the last check_stall
    _progress_wall: float = 0.0  # wall time [s] of the last check_stall that saw progress
    _misses_at_progress: int = 0
    _t_at_progress: float = 0.0

    def on_odom(self, msg) -> None:
        x, y, _, v, _ = odom_state(msg)
        if not math.isnan(self.x):
            self.path_length_m += math.hypot(x - self.x, y - self.y)
        self.x, self.y, self.v = x, y, v

    def on_sim_status(self, msg) -> None:
        t = to_sec(msg.header.stamp)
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
                self.finish(False, f"collision with {msg.last_contact or 'something'}")
        if msg.goal_reached and self.t_goal is None:
            self.t_goal = self.t
            self.finish(True, "goal_reached")
        if self.t >= self.timeout_s and not self.outcome.done:
            self.finish(False, f"timeout after {self.timeout_s:g} s of sim time")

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
        return {
            "reached": bool(self.outcome.reached),
            "collisions": int(self.collisions),
            "time_s": round(self.time_s, 3),
            "path_length_m": round(self.path_length_m, 3),
            "min_clearance_m": (round(self.min_clearance_m, 3) if math.isfinite(self.min_clearance_m) else None),
            "log": log,
            "reason": self.outcome.reason,
        }
