"""Stuck detection and recovery; time comes only from the input stamps.

Rules:
- Progress is the fall of the remaining distance to the goal (along the key nodes for idwa,
  straight for dwa), measured at the odometry pose: a ratchet that moves only when the remaining
  distance falls `stuck_progress_m` below its last mark. When it has not moved within
  `stuck_window_s` of stamps, the robot is stuck. What the controller commands, or whether the
  planner answers, does not count: only ground covered toward the goal.
- A new plan for the same goal does not restart the window: the mark is carried over to the new
  path (`rebase`: shifted by the difference of the two paths' remaining distances at the pose), so
  the robot stays as far behind its best as it was. A plan that the recovery itself asked for, and
  that changes nothing on the ground, so changes nothing here.
- Recovery: brake along the current arc (the one the last step found free) to a halt, then rotate
  in place toward the side the scan shows more free (Table 4 has v_min = 0, so no backing off),
  until turned `recovery_turn_rad` or `recovery_timeout_s` passes. A rotation in place cannot bring a
  disc nearer anything. The output asks the planner to replan from here while recovering.
- After a recovery the window starts again from its end, measured from where the robot then is
  (`restart`); a second mark keeps the best, and only progress past the best before the recovery
  resets the recovery count.
- After `max_recoveries` recoveries without progress in between, the controller reports `stuck`
  and holds still (braking) until a new goal.
"""
from __future__ import annotations

import math

import numpy as np

from wolfnav.controller.window import brake_command
from wolfnav.world.geometry import wrap_angle
from wolfnav.world.robot import RobotLimits


class ProgressMonitor:
    """Two ratchets on the remaining distance. The window mark says when the robot has not moved
    `progress_m` toward the goal for `window_s` (`update` returns True: stalled); the best mark says
    when it has got `progress_m` past its best since the goal was set (`progressed`: the recovery
    count may start again). After a recovery the window mark starts from where the robot is
    (`restart`), the best mark stays."""

    def __init__(self, window_s: float, progress_m: float):
        self.window_s = window_s
        self.progress_m = progress_m
        self.reset()

    def reset(self) -> None:
        self._window: tuple[float, float | None] | None = None  # (stamp, remaining) of the last progress
        self._best: float | None = None  # remaining at the best mark
        self.progressed = False  # the last update got past the best mark

    def update(self, stamp_s: float, remaining_m: float) -> bool:
        """Record one step; True when no progress was made over the window."""
        if self._window is None or self._best is None or stamp_s < self._window[0]:  # first, or time went back
            self._window, self._best, self.progressed = (stamp_s, remaining_m), remaining_m, False
            return False
        if self._window[1] is None:  # the first step after a restart sets where the window starts
            self._window = (self._window[0], remaining_m)
        self.progressed = remaining_m <= self._best - self.progress_m
        if self.progressed:
            self._best = remaining_m
        if remaining_m <= self._window[1] - self.progress_m:
            self._window = (stamp_s, remaining_m)
            return False
        return stamp_s - self._window[0] >= self.window_s

    def rebase(self, shift_m: float) -> None:
        """A new path: its remaining distance at the pose is shift_m more than the old one's. Both
        marks move with it and the window's time stays, so that a plan arriving is no progress."""
        if self._window is not None and self._window[1] is not None:
            self._window = (self._window[0], self._window[1] + shift_m)
        if self._best is not None:
            self._best += shift_m

    def restart(self, stamp_s: float) -> None:
        """A fresh window from stamp_s (a recovery has ended), measured from wherever the next step
        finds the robot: a robot that slid back while nothing was admissible (chaos run 32: 3 m)
        must not count as stalled in every window until it is back. The best mark stays, so only
        ground covered past the best before the recovery resets the recovery count (chaos run 27)."""
        if self._window is not None:
            self._window = (stamp_s, None)
        self.progressed = False


def free_side(bearings: np.ndarray, ranges: np.ndarray, range_max_m: float) -> float:
    """+1 to turn left, −1 to turn right: the half of the scan with more room (no return = range_max)."""
    r = np.minimum(np.where(np.isfinite(ranges), ranges, range_max_m), range_max_m)
    b = wrap_angle(bearings)
    left, right = r[b > 0], r[b < 0]
    return 1.0 if (left.mean() if left.size else 0.0) >= (right.mean() if right.size else 0.0) else -1.0


class RotateRecovery:
    """Brake to a halt along the current arc, then rotate in place by a fixed angle, within the window limits."""

    def __init__(self, lim: RobotLimits, dt: float, turn_rad: float, timeout_s: float):
        self.lim, self.dt, self.turn_rad, self.timeout_s = lim, dt, turn_rad, timeout_s
        self.active = False

    def start(self, stamp_s: float, heading: float, direction: float) -> None:
        self.active = True
        self._t0, self._last_heading, self._turned, self._dir = stamp_s, heading, 0.0, direction
        self._halted = False

    def step(self, stamp_s: float, heading: float, v: float, w: float) -> tuple[float, float]:
        """The next command; clears `active` when done."""
        if self._halted:  # only the turn in place counts, not the arc braked along
            self._turned += abs(math.remainder(heading - self._last_heading, 2.0 * math.pi))
        self._last_heading = heading
        if self._turned >= self.turn_rad or stamp_s - self._t0 >= self.timeout_s:
            self.active = False
            return brake_command(v, w, self.lim, self.dt, keep_curvature=True)
        if not self._halted and v > self.lim.max_decel_mps2 * self.dt + 1e-9:
            # still rolling: the arc the last step found free is the one to stop on; turning while
            # rolling would bend the path somewhere no step has checked
            return brake_command(v, w, self.lim, self.dt, keep_curvature=True)
        self._halted = True
        v_cmd, _ = brake_command(v, w, self.lim, self.dt)
        w_target = self._dir * self.lim.max_yaw_rate_rps
        step = (self.lim.max_yaw_accel_rps2 if abs(w_target) > abs(w) else self.lim.max_yaw_decel_rps2) * self.dt
        w_cmd = w + float(np.clip(w_target - w, -step, step))
        return v_cmd, w_cmd
