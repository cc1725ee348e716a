"""A differential-drive base driven like a real motor controller (pure: time is passed in).

    base = DiffDriveBase(limits)
    base.set_command(v, w, t)     # from cmd_vel; non-finite commands are ignored and counted
    v, w = base.step(dt, t)       # the velocity the wheels hold over [t, t + dt]

Each step the actual speed moves toward the command, separately for v and ω: at most
`max_accel` while its magnitude grows, at most `max_decel` while it shrinks (through zero, it
first brakes to zero at `max_decel`, then speeds up the other way at `max_accel`, within one
step). Commands are clamped to the limits. Watchdog: when no valid command came for
`watchdog_s` (0.5 s), the base brakes to a stop on the arc it is driving, as a motor controller
does when its host goes quiet: v and ω fall together, ω/v kept, at the braking limits (`brake_on_arc`).

Why on the arc: the controller's admissibility (24) checks that a command held and then braked at vb
along its own arc stops short of what it saw. Chaos run 41's base braked v at 0.4 m/s² but ω to 0
within 0.06 s after a controller's SIGKILL: a straight line instead of the checked arc.
Why still 0.5 s: admissibility assumes a hold of one control period (0.1 s), so a shorter hold would
keep nearer that promise, but at --rate 1 on a loaded machine a 0.2 s hold would brake a healthy
robot whenever a command is 0.1 s late, about one in a hundred by the chaos bench's scan-to-cmd_vel
p99. The gap (0.4 s more at the commanded speed after a controller dies) is open in issue 14: the place to
close it is the admissibility's hold, not the watchdog.
"""
from __future__ import annotations

import math

from wolfnav.world.robot import RobotLimits

WATCHDOG_S = 0.5  # tolerates command jitter at real time on a loaded machine (see above)


def approach(current: float, target: float, accel: float, decel: float, dt: float) -> float:
    """`current` moved toward `target` over dt: `accel` while |speed| grows, `decel` while it shrinks."""
    if current == target:
        return current
    if current != 0.0 and (target / current < 0.0 or target == 0.0):
        # Braking toward zero first (the target is zero or on the other side of it).
        t_stop = abs(current) / decel
        if t_stop >= dt:
            return current - math.copysign(decel * dt, current)
        current, dt = 0.0, dt - t_stop
        if target == 0.0:
            return 0.0
    if abs(target) > abs(current):
        step = accel * dt
    else:
        step = decel * dt
    if abs(target - current) <= step:
        return target
    return current + math.copysign(step, target - current)


def brake_on_arc(v: float, w: float, decel: float, yaw_decel: float, dt: float) -> tuple[float, float]:
    """(v, ω) braked over dt toward (0, 0) by one common fraction, so that ω/v, the arc, is kept: v
    falls at `decel` unless ω would then fall faster than `yaw_decel`, in which case ω falls at that
    rate and v with it. Both reach zero at the same instant."""
    t_stop = max(abs(v) / decel, abs(w) / yaw_decel)
    if t_stop <= dt:
        return 0.0, 0.0
    keep = 1.0 - dt / t_stop
    return v * keep, w * keep


class DiffDriveBase:
    """The robot's base: commanded and actual (v [m/s], ω [rad/s]) under RobotLimits."""

    def __init__(self, limits: RobotLimits, watchdog_s: float = WATCHDOG_S):
        self.limits = limits
        self.watchdog_s = watchdog_s
        self.v = 0.0  # actual forward speed [m/s]
        self.w = 0.0  # actual yaw rate [rad/s]
        self.cmd_v = 0.0  # clamped command [m/s]
        self.cmd_w = 0.0  # clamped command [rad/s]
        self.last_command_t: float | None = None  # sim time of the last valid command
        self.ignored_commands = 0  # non-finite commands dropped
        self.clamped_commands = 0  # valid commands outside the limits
        self.watchdog_trips = 0  # times the watchdog took over
        self._stopped_by_watchdog = False

    def set_command(self, v: float, w: float, t: float) -> bool:
        """Take a velocity command at sim time t; returns False (and counts it) if not finite."""
        if not (math.isfinite(v) and math.isfinite(w)):
            self.ignored_commands += 1
            return False
        lim = self.limits
        cv = min(max(v, lim.min_speed_mps), lim.max_speed_mps)
        cw = min(max(w, -lim.max_yaw_rate_rps), lim.max_yaw_rate_rps)
        if cv != v or cw != w:
            self.clamped_commands += 1
        self.cmd_v, self.cmd_w = cv, cw
        self.last_command_t = t
        self._stopped_by_watchdog = False
        return True

    def watchdog_active(self, t: float) -> bool:
        """True when no valid command came within `watchdog_s` before t (or none ever)."""
        return self.last_command_t is None or t - self.last_command_t >= self.watchdog_s

    def step(self, dt: float, t: float) -> tuple[float, float]:
        """Update the actual speeds over [t, t + dt]; returns (v, ω) held over that interval."""
        lim = self.limits
        if self.watchdog_active(t):
            if not self._stopped_by_watchdog and self.last_command_t is not None:
                self.watchdog_trips += 1
            self._stopped_by_watchdog = True
            self.v, self.w = brake_on_arc(self.v, self.w, lim.max_decel_mps2, lim.max_yaw_decel_rps2, dt)
            return self.v, self.w
        self.v = approach(self.v, self.cmd_v, lim.max_accel_mps2, lim.max_decel_mps2, dt)
        self.w = approach(self.w, self.cmd_w, lim.max_yaw_accel_rps2, lim.max_yaw_decel_rps2, dt)
        return self.v, self.w
