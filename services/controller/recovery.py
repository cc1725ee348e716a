"""Stuck detection and recovery; time comes only from the input stamps.

Rules:
- Progress is the fall of the remaining distance to the goal (along the key nodes for idwa,
  straight for dwa). When it has not fallen by `stuck_progress_m` within `stuck_window_s` of
  stamps, the robot is stuck.
- Recovery: brake, then rotate in place toward the side the scan shows more free (Table 4 has
  v_min = 0, so no backing off), until turned `recovery_turn_rad` or `recovery_timeout_s` passes.
  The output asks the planner to replan from here while recovering.
- After `max_recoveries` recoveries without progress in between, the controller reports `stuck`
  and holds still (braking) until a new plan or goal arrives.
"""
from __future__ import annotations

import math

import numpy as np

from wolfnav.controller.window import brake_command
from wolfnav.world.geometry import wrap_angle
from wolfnav.world.robot import RobotLimits


class ProgressMonitor:
    def __init__(self, window_s: float, progress_m: float):
        self.window_s = window_s
        self.progress_m = progress_m
        self.reset()

    def reset(self) -> None:
        self._anchor: tuple[float, float] | None = None  # (stamp, remaining) of the last progress
        self.progressed = False  # the last update made progress

    def update(self, stamp_s: float, remaining_m: float) -> bool:
        """Record one step; True when no progress was made over the window."""
        if self._anchor is None or remaining_m <= self._anchor[1] - self.progress_m or stamp_s < self._anchor[0]:
            self.progressed = self._anchor is not None
            self._anchor = (stamp_s, remaining_m)
            return False
        self.progressed = False
        return stamp_s - self._anchor[0] >= self.window_s


def free_side(bearings: np.ndarray, ranges: np.ndarray, range_max_m: float) -> float:
    """+1 to turn left, −1 to turn right: the half of the scan with more room (no return = range_max)."""
    r = np.minimum(np.where(np.isfinite(ranges), ranges, range_max_m), range_max_m)
    b = wrap_angle(bearings)
    left, right = r[b > 0], r[b < 0]
    return 1.0 if (left.mean() if left.size else 0.0) >= (right.mean() if right.size else 0.0) else -1.0


class RotateRecovery:
    """Rotate in place by a fixed angle, within the window limits."""

    def __init__(self, lim: RobotLimits, dt: float, turn_rad: float, timeout_s: float):
        self.lim, self.dt, self.turn_rad, self.timeout_s = lim, dt, turn_rad, timeout_s
        self.active = False

    def start(self, stamp_s: float, heading: float, direction: float) -> None:
        self.active = True
        self._t0, self._last_heading, self._turned, self._dir = stamp_s, heading, 0.0, direction

    def step(self, stamp_s: float, heading: float, v: float, w: float) -> tuple[float, float]:
        """The next command; clears `active` when done."""
        self._turned += abs(math.remainder(heading - self._last_heading, 2.0 * math.pi))
        self._last_heading = heading
        if self._turned >= self.turn_rad or stamp_s - self._t0 >= self.timeout_s:
            self.active = False
            return brake_command(v, w, self.lim, self.dt)
        v_cmd, _ = brake_command(v, w, self.lim, self.dt)
        w_target = self._dir * self.lim.max_yaw_rate_rps
        step = (self.lim.max_yaw_accel_rps2 if abs(w_target) > abs(w) else self.lim.max_yaw_decel_rps2) * self.dt
        w_cmd = w + float(np.clip(w_target - w, -step, step))
        return v_cmd, w_cmd
