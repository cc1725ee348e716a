"""The differential-drive base: clamping, acceleration and braking limits, the watchdog."""
from __future__ import annotations

import math

import numpy as np
import pytest

from wolfnav.sim2d.base import WATCHDOG_S, DiffDriveBase, approach, brake_on_arc
from wolfnav.world.robot import RobotLimits

DT = 0.01
LIM = RobotLimits()  # 1.5 m/s, 30°/s, 0.2 m/s², 40°/s², braking 0.4 m/s², 80°/s²


def run(base, seconds, t0=0.0, command=None):
    """Step the base for `seconds`, re-sending `command` every step when given; returns the end time."""
    n = int(round(seconds / DT))
    t = t0
    for _ in range(n):
        if command is not None:
            base.set_command(*command, t)
        base.step(DT, t)
        t = round(t + DT, 10)
    return t


def test_commands_are_clamped_to_the_limits():
    base = DiffDriveBase(LIM)
    assert base.set_command(5.0, -3.0, 0.0)
    assert (base.cmd_v, base.cmd_w) == (1.5, -math.radians(30.0))
    assert base.set_command(-1.0, 0.1, 0.0)
    assert base.cmd_v == 0.0  # min_speed 0: no reverse by default
    assert base.clamped_commands == 2


def test_non_finite_commands_are_ignored_and_counted():
    base = DiffDriveBase(LIM)
    base.set_command(0.5, 0.1, 0.0)
    for bad in [(math.nan, 0.0), (0.2, math.inf), (-math.inf, math.nan)]:
        assert not base.set_command(*bad, 0.1)
    assert base.ignored_commands == 3
    assert (base.cmd_v, base.cmd_w, base.last_command_t) == (0.5, 0.1, 0.0)


def test_speeding_up_is_limited_by_max_accel():
    base = DiffDriveBase(LIM)
    run(base, 2.0, command=(1.0, math.radians(30.0)))
    assert base.v == pytest.approx(0.2 * 2.0)  # 0.2 m/s² for 2 s
    assert base.w == pytest.approx(math.radians(30.0))  # 40°/s² reaches 30°/s in 0.75 s
    run(base, 3.0, t0=2.0, command=(1.0, 0.0))
    assert base.v == pytest.approx(1.0)  # reached after 5 s, then held
    assert base.w == 0.0  # 30°/s braked at 80°/s² in 0.375 s


def test_slowing_down_is_limited_by_max_decel():
    base = DiffDriveBase(LIM)
    t = run(base, 6.0, command=(1.0, 0.0))
    assert base.v == pytest.approx(1.0)
    run(base, 1.0, t0=t, command=(0.2, 0.0))
    assert base.v == pytest.approx(1.0 - 0.4 * 1.0)  # braking at 0.4 m/s², still above 0.2


def test_reversing_yaw_brakes_through_zero_then_accelerates():
    w_max = math.radians(30.0)
    # From +30°/s to -30°/s: 0.375 s braking at 80°/s², then 40°/s² the other way.
    w = approach(w_max, -w_max, LIM.max_yaw_accel_rps2, LIM.max_yaw_decel_rps2, 0.5)
    assert w == pytest.approx(-math.radians(40.0) * (0.5 - 0.375))


def test_watchdog_brakes_on_the_commanded_arc_after_its_hold():
    # Chaos run 41: after the hold the base braked v at 0.4 m/s² but ω to 0 within 0.06 s, so the
    # robot drove straight instead of along the commanded arc.
    base = DiffDriveBase(LIM)
    t = run(base, 8.0, command=(1.5, -0.5))
    assert (base.v, base.w) == pytest.approx((1.5, -0.5))
    t_last = base.last_command_t
    t = run(base, WATCHDOG_S - DT, t0=t)  # silence: the command is held until WATCHDOG_S after the last one
    assert (base.v, base.w) == pytest.approx((1.5, -0.5)) and base.watchdog_trips == 0
    x = y = th = 0.0
    vs = []
    while base.v > 0.0 or base.w != 0.0:
        v, w = base.step(DT, t)
        t = round(t + DT, 10)
        vs.append(v)
        if v > 0.0:
            assert w / v == pytest.approx(-1.0 / 3.0, rel=0.01)  # on the commanded arc until the halt
        x, y, th = x + v * math.cos(th) * DT, y + v * math.sin(th) * DT, th + w * DT
        assert len(vs) < 1000
    assert base.watchdog_trips == 1 and base.watchdog_active(t)
    assert t_last + WATCHDOG_S - DT <= t - len(vs) * DT <= t_last + WATCHDOG_S + 1e-9  # tripped on time
    # v fell at the braking limit: stopped 1.5 / 0.4 s after the trip, after v²/2b along the arc
    assert len(vs) * DT == pytest.approx(1.5 / 0.4, abs=2 * DT)
    assert sum(vs) * DT == pytest.approx(1.5 ** 2 / (2 * 0.4), abs=0.02)
    assert np.diff(vs[:-1]) == pytest.approx(-0.4 * DT, abs=1e-9)
    r = 3.0  # the arc of radius v/|ω| round (0, -3): where the robot stops
    assert math.hypot(x, y + r) == pytest.approx(r, abs=0.01)
    run(base, 1.0, t0=t)
    assert (base.v, base.w) == (0.0, 0.0) and base.watchdog_trips == 1


def test_watchdog_brake_on_a_tight_arc_is_bound_by_the_yaw_braking_limit():
    # ω/v large (a slow tight turn): ω falls at 80°/s² and v with it, both to 0 together
    v, w = 0.1, 0.5
    n = 0
    while v > 0.0:
        v2, w2 = brake_on_arc(v, w, LIM.max_decel_mps2, LIM.max_yaw_decel_rps2, DT)
        assert abs(w - w2) <= LIM.max_yaw_decel_rps2 * DT + 1e-12 and v - v2 <= LIM.max_decel_mps2 * DT + 1e-12
        if v2 > 0.0:
            assert w2 / v2 == pytest.approx(5.0)
        v, w, n = v2, w2, n + 1
    assert w == 0.0 and n == math.ceil(0.5 / LIM.max_yaw_decel_rps2 / DT)


def test_invalid_commands_do_not_feed_the_watchdog():
    base = DiffDriveBase(LIM)
    base.set_command(0.5, 0.0, 0.0)
    base.set_command(math.nan, 0.0, 0.4)
    assert base.watchdog_active(0.5)


def test_a_new_command_after_the_watchdog_drives_again():
    base = DiffDriveBase(LIM)
    t = run(base, 1.0, command=(0.5, 0.0))
    t = run(base, 2.0, t0=t)
    assert base.v == 0.0
    run(base, 1.0, t0=t, command=(0.5, 0.0))
    assert base.v == pytest.approx(0.2)
