"""Braking admissibility (ours, `braking_admissibility`) and a tracker that is ready at once, on
analytic worlds: ray-cast scans of discs and walls, no simulator."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from _ctrlworld import World
from wolfnav.controller import ControllerConfig, Input, make_controller
from wolfnav.controller import density, safety, tracking, window
from wolfnav.errors import InputError

R = 0.2
SAFE = ControllerConfig(braking_admissibility=True)


def wall_ahead(d: float) -> World:
    """A wall across the robot's way, d ahead of the robot's center at the origin (heading +x)."""
    return World(walls=[((d, -3.0), (d, 3.0))])


def straight_admissible(d: float, v0: float) -> tuple[np.ndarray, np.ndarray]:
    """(v, admissible) of the straight candidates of one step at speed v0 toward the wall (without the
    contact_time_s floor, which at low speeds asks for more room than braking does)."""
    ctrl = make_controller("idwa", replace(SAFE, contact_time_s=0.0))
    world = wall_ahead(d)
    out = ctrl.step(Input(0.0, (0.0, 0.0, 0.0), (v0, 0.0), world.scan((0.0, 0.0, 0.0), 0.0), None,
                          [(0.0, 0.0), (d + 5.0, 0.0)]))
    c = out.candidates
    straight = np.abs(c.w) < 1e-9
    return c.v[straight], c.admissible[straight], out


@pytest.mark.parametrize("v0", [0.4, 0.8, 1.2])
def test_a_robot_toward_a_wall_is_admissible_iff_it_can_brake_before_it(v0):
    # v²/(2·vb) + v·Δt (the held period) + r + the contact margin against the wall's distance d,
    # within one rollout step of v·Δt (the free arc ends at the last pose before the contact).
    cfg = SAFE
    vb, dt = cfg.limits.max_decel_mps2, cfg.control_period_s
    need = float(safety.stopping_distance(np.array([v0]), dt, vb)[0]) + R + cfg.contact_margin_m
    v, ok, _ = straight_admissible(need + 2 * v0 * dt + 0.05, v0)  # room enough: every straight pair fits
    assert ok[v <= v0].all()
    v, ok, out = straight_admissible(need - 0.02, v0)  # short of it: none that does not slow down fits
    assert not ok[v >= v0].any()
    v, ok, out = straight_admissible(R + v0 * v0 / (2 * vb) - 0.05, v0)  # cannot stop at all: brake
    assert not ok.any() or out.status == "ok"  # turning away may still be admissible, straight never
    if out.status == "no_admissible":
        assert out.v == pytest.approx(max(0.0, v0 - vb * dt))


def test_stopping_distance_and_can_stop():
    v = np.array([0.0, 1.0, 1.5])
    d = safety.stopping_distance(v, 0.1, 0.4)
    assert d == pytest.approx([0.0, 0.1 + 1.25, 0.15 + 2.8125])
    assert safety.can_stop(np.array([0.0, 1.36, 2.9]), v, 0.1, 0.4).tolist() == [True, True, False]
    assert safety.can_stop(np.array([np.inf]), np.array([2.0]), 0.1, 0.4).all()


def crossing(cx: float, cy: float, vy: float, sigma: float = 0.0) -> tracking.MovingObstacle:
    return tracking.MovingObstacle((cx, cy), 0.3, (0.0, vy), 0, speed_sigma_mps=sigma)


def admissible_against(m, v0: float, w=(0.0,)):
    cfg = SAFE
    v = np.full(len(w), v0)
    w = np.asarray(w, dtype=float)
    local = window.rollout(v, w, cfg.control_period_s, cfg.steps)
    return safety.mover_admissible(local, v, cfg.control_period_s, cfg.limits.max_decel_mps2, cfg.stop_wait_s,
                                   [m], (0.0, 0.0, 0.0), R, cfg.contact_margin_m, cfg.sweep_ahead_s,
                                   cfg.prediction_growth_mps, cfg.uncertainty_k)[0]


def test_a_mover_crossing_ahead_rejects_the_rollout_that_would_meet_it():
    # A disc comes up x = 1.6 at 0.5 m/s, 1.5 m to the side. At 1.2 m/s the robot needs 1.92 m to stop:
    # its braking path ends in the disc's lane as the disc gets there, so straight on is rejected.
    m = crossing(1.6, -1.5, 0.5)
    assert not admissible_against(m, 1.2)[0]
    # slow (0.3 m/s: 0.14 m to stop) it stops well short of the lane: admissible
    assert admissible_against(m, 0.3)[0]
    # the disc already past the robot's line, going away: crossing behind it is admissible
    assert admissible_against(crossing(1.6, 1.0, 0.5), 1.2)[0]
    # the uncertainty grows the swept area: a lane just clear with a sure velocity is not with an unsure one
    far = crossing(3.2, -1.5, 0.5)
    assert admissible_against(far, 1.2)[0]
    assert not admissible_against(crossing(3.2, -1.5, 0.5, sigma=0.4), 1.2)[0]


def test_swept_clearance_is_the_distance_to_the_capsule():
    m = crossing(2.0, 0.0, 1.0)  # from (2, 0) to (2, 1) over 1 s
    xy = np.array([[[0.0, 0.5], [2.0, 3.0]]])
    d = safety.swept_clearance(xy, np.array([0.0, 1.0]), [m], (0.0, 0.0, 0.0), 1.0, 0.0, 0.0)
    assert d[0, 0] == pytest.approx(2.0 - 0.3)  # beside the capsule's middle
    assert d[0, 1] == pytest.approx(1.0 - 0.3)  # at τ = 1 the capsule runs (2, 1) -> (2, 2)
    assert np.isinf(safety.swept_clearance(xy, np.array([0.0, 1.0]), [], (0.0, 0.0, 0.0), 1.0, 0.0, 0.0)).all()


def test_with_nothing_admissible_the_base_brakes_and_never_drives_on():
    # The robot at 1.2 m/s; a disc comes down 2.2 m ahead at 0.5 m/s (the "going on through" scene of
    # test_tracking): braking admissibility does not go on through nor evade, it brakes or picks a
    # pair whose braking path stays off the disc's swept area.
    world = World(walls=[((-1.0, -4.0), (12.0, -4.0)), ((-1.0, 4.0), (12.0, 4.0))],
                  movers=[(3.88, 3.6, 0.3, 0.0, -0.5)])
    ctrl = make_controller("idwa", SAFE)
    path = [(0.0, 0.0), (11.0, 0.0)]
    for k in range(15):
        t = 0.1 * k
        pose = (1.2 * t, 0.0, 0.0)
        out = ctrl.step(Input(t, pose, (1.2, 0.0), world.at(t).scan(pose, t), None, path))
    assert out.moving
    assert "going on through" not in out.reason and "evading" not in out.reason and "backing" not in out.reason
    if out.status == "no_admissible":  # at least a full period's braking (committed: from the last command)
        assert out.v <= 1.2 - SAFE.limits.max_decel_mps2 * SAFE.control_period_s + 1e-9


def test_switch_is_in_config_and_validated():
    assert ControllerConfig().braking_admissibility is False  # plain idwa and dwa as they were
    with pytest.raises(InputError):
        ControllerConfig(braking_admissibility="yes")
    with pytest.raises(InputError):
        ControllerConfig(warmup_scans=1.5)


# -- tracking ready at once ---------------------------------------------------------------------

ROOM = [((-1.0, -4.0), (12.0, -4.0)), ((12.0, -4.0), (12.0, 4.0)), ((12.0, 4.0), (-1.0, 4.0)),
        ((-1.0, 4.0), (-1.0, -4.0))]


def returns(world: World, pose, t: float) -> density.Returns:
    s = world.at(t).scan(pose, t)
    return density.returns_from_scan(s.ranges, s.angle_min, s.angle_increment, s.range_min, s.range_max)


@pytest.mark.parametrize("speed,heading", [(0.3, -math.pi / 2), (0.5, math.pi * 0.75), (0.8, math.pi),
                                           (1.2, -math.pi / 2)])
def test_a_mover_coming_into_view_is_confirmed_within_3_scans_its_velocity_within_10_percent_after_5(speed, heading):
    # A disc r 0.3 at a known speed comes into view (as from behind something) 4 m from a robot
    # standing in a walled room, beside a static disc, after the tracker has run for 1 s.
    vx, vy = speed * math.cos(heading), speed * math.sin(heading)
    world = World(discs=[(2.0, -2.5, 0.4)], walls=ROOM, movers=[(4.0, 1.5, 0.3, vx, vy)])
    empty = World(discs=[(2.0, -2.5, 0.4)], walls=ROOM)
    tr = tracking.Tracker()
    pose = (0.0, 0.0, 0.0)
    for k in range(15):
        t = 0.1 * k
        seen = tr.update(t, pose, returns(empty if k < 10 else world, pose, t))
        assert len(seen.moving) == (k >= 12), f"scan {k - 9} in view"  # the 3rd scan in view confirms it
    m = seen.moving[0]  # the 5th scan in view
    assert math.hypot(m.velocity[0] - vx, m.velocity[1] - vy) <= 0.1 * speed
    assert m.speed_sigma_mps >= 0.0


@pytest.mark.parametrize("speed,confirmed_by", [(0.3, 9), (0.5, 4), (0.8, 3), (1.2, 3)])
def test_a_fresh_tracker_confirms_a_mover_it_sees_from_its_first_scan(speed, confirmed_by):
    # A restarted controller: no scan before. What was free is read from the oldest scan once 0.2 s
    # old, so a fast mover is confirmed by the 3rd scan; a slow one needs to leave its place first.
    world = World(discs=[(2.0, -2.5, 0.4)], walls=ROOM, movers=[(4.0, 1.5, 0.3, 0.0, -speed)])
    tr = tracking.Tracker()
    first = None
    for k in range(10):
        seen = tr.update(0.1 * k, (0.0, 0.0, 0.0), returns(world, (0.0, 0.0, 0.0), 0.1 * k))
        first = first or (k + 1 if seen.moving else None)
    assert tr.scans == 10 and first is not None and first <= confirmed_by
    assert seen.moving[0].velocity == pytest.approx((0.0, -speed), abs=0.1 * speed)


def test_the_restart_speed_cap_holds_until_the_tracker_has_3_scans():
    cfg = ControllerConfig()
    ctrl = make_controller("idwa", cfg)
    world = World(walls=ROOM)
    path = [(0.0, 0.0), (11.0, 0.0)]
    for k in range(4):
        t = 0.1 * k
        out = ctrl.step(Input(t, (0.0, 0.0, 0.0), (1.0, 0.0), world.scan((0.0, 0.0, 0.0), t), None, path))
        if k < cfg.warmup_scans - 1:  # this scan counted; the window's braking limit still holds: from 1 m/s no lower than 0.96
            assert out.v <= max(cfg.warmup_speed_mps, 1.0 - cfg.limits.max_decel_mps2 * 0.1) + 1e-9
        else:
            assert out.v > 1.0
