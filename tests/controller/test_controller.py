"""Values of the controller core on tiny analytic worlds (no simulator, no clock)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from _ctrlworld import World, simulate, step_base
from wolfnav.controller import ControllerConfig, Input, Status, make_controller
from wolfnav.controller import density, window
from wolfnav.controller.fusion import GlobalPath, LocalGoals, goal_reached, resample
from wolfnav.world.robot import RobotLimits

LIM = RobotLimits()
R = 0.2


def step_once(name, world, pose, vel, goal, path=None, t=0.0, config=None):
    ctrl = make_controller(name, config)
    return ctrl.step(Input(t, pose, vel, world.scan(pose, t), goal, path))


# -- DWA pieces (Sec. 4) ------------------------------------------------------------------------

def test_dynamic_window_uses_acceleration_and_braking():
    win = window.dynamic_window(1.0, 0.0, LIM, 0.1)
    assert win.v_lo == pytest.approx(1.0 - 0.04) and win.v_hi == pytest.approx(1.0 + 0.02)
    win = window.dynamic_window(1.49, 0.5, LIM, 0.1)  # clipped by (22)
    assert win.v_hi == pytest.approx(1.5) and win.w_hi == pytest.approx(math.radians(30))
    assert win.w_lo == pytest.approx(0.5 - math.radians(80) * 0.1)


def test_rollout_follows_formula_21():
    poses = window.rollout(np.array([1.0]), np.array([0.5]), 0.1, 30)
    assert poses.shape == (1, 31, 3)
    x, y, th = 0.0, 0.0, 0.0
    for _ in range(30):
        x, y, th = x + math.cos(th) * 0.1, y + math.sin(th) * 0.1, th + 0.05
    assert poses[0, -1] == pytest.approx([x, y, th])


def test_braking_admissibility_formula_24():
    v = np.array([0.5, 1.0, 0.0])
    w = np.array([0.0, 0.0, 0.5])
    free = np.array([0.5, 1.0, 0.0])  # 0.5 m free: v <= sqrt(2·0.5·0.4) = 0.632
    assert window.admissible(v, w, free, LIM).tolist() == [True, False, True]


def test_contact_rule_inside_the_margin_and_within_the_floor():
    # clearance per pose (now, then 3 steps); margin 0.1, slack 0.03, floor 0.05
    clr = np.array([
        [0.08, 0.07, 0.06, 0.055],  # along a jamb, within the slack: free
        [0.08, 0.07, 0.05, 0.04],  # into the floor: a contact at the second step
        [0.046, 0.047, 0.049, 0.052],  # within the floor already, moving off: free
        [0.046, 0.046, 0.046, 0.046],  # within the floor, keeping its distance (turning in place): free
        [0.046, 0.047, 0.045, 0.06],  # within the floor, nearer than now: a contact
    ])
    free, idx = window.free_length(clr, np.full(5, 0.1), 0.1, 0.1, with_index=True, slack_m=0.03, floor_m=0.05)
    assert free.tolist() == pytest.approx([np.inf, 0.01, np.inf, np.inf, 0.01])
    assert idx.tolist() == [3, 1, 3, 3, 1]


def test_halted_within_the_safety_margin_it_drives_off():
    # 0.046 m off a wall, inside the 0.05 m margin (chaos run 27, braked to a halt there), facing
    # along it: before, every pose of a move off was "within the floor", only turning in place was
    # admissible and the robot stood with "ok" at v = 0
    world = World(walls=[((-3.0, 0.0), (3.0, 0.0))])
    pose = (0.0, R + 0.046, math.radians(30))
    out = step_once("idwa", world, pose, (0.0, 0.0), (3.0, 1.0), [(0.0, R + 0.046), (3.0, 1.0)])
    assert out.status == Status.OK and out.v > 0.0
    assert out.candidates.admissible[out.candidates.v > 0].any()


def test_distance_field_matches_brute_force():
    rng = np.random.default_rng(1)
    pts = rng.uniform(-3, 3, (300, 2))
    q = rng.uniform(-2, 2, (500, 2))
    exact = np.min(np.linalg.norm(q[:, None] - pts[None], axis=2), axis=1)
    got = window.point_clearance(q, pts, reach_m=1.5, res_m=0.05, refine_below_m=0.4)
    near = exact < 1.2
    assert np.all(got[near] >= exact[near] - 1e-12)  # always a real point's distance
    assert np.max(got[near] - exact[near]) < 0.15  # coarse bound 2·√2·res
    close = exact < 0.25
    assert np.max(got[close] - exact[close]) < 0.03  # refined where contact is decided


def test_candidate_count_and_rollout_steps():
    out = step_once("dwa", World(), (0, 0, 0), (0.5, 0), (5, 0))
    assert out.candidates.v.size >= 400 and out.candidates.poses.shape[1] - 1 >= 30


# -- safety ------------------------------------------------------------------------------------

def test_never_picks_a_colliding_trajectory():
    world = World(discs=[(1.5, 0.0, 0.4), (1.2, 0.9, 0.3), (1.4, -0.9, 0.3), (3.0, 0.3, 0.5)])
    rng = np.random.default_rng(3)
    for _ in range(30):
        vel = (float(rng.uniform(0, 1.0)), float(rng.uniform(-0.4, 0.4)))
        out = step_once("dwa", world, (0.0, 0.0, float(rng.uniform(-0.6, 0.6))), vel, (5.0, 0.0))
        if out.status == Status.OK:
            # A contact may lie late in the horizon, beyond contact_time_s and the braking distance
            # of (24); the rollout before it is free, for the winner and every admissible pair.
            k = int(out.candidates.contact[int(np.argmin(out.candidates.total))])
            assert world.clearance(out.trajectory[:k + 1, :2], R).min() > 0.0
            ok = np.flatnonzero(out.candidates.admissible)
            for i in ok:
                poses = out.candidates.poses[i, :int(out.candidates.contact[i]) + 1]
                assert world.clearance(poses[:, :2], R).min() > 0.0
                free = out.candidates.v[i] * 0.1 * int(out.candidates.contact[i])
                assert free >= out.candidates.v[i] * 2.0 - 1e-9  # no contact within contact_time_s


def test_stops_before_a_wall_it_cannot_turn_away_from():
    world = World(walls=[((3.0, -20.0), (3.0, 20.0))])
    ctrl = make_controller("dwa")
    poses, outs = simulate(ctrl, world, (0.0, 0.0, 0.0), (10.0, 0.0), seconds=12.0, vel=(1.2, 0.0))
    assert world.clearance(poses[:, :2], R).min() > ctrl.config.contact_margin_m - 0.03
    assert outs[-1].v < 0.2 and poses[-1, 0] < 3.0 - R - ctrl.config.contact_margin_m + 0.03


def test_no_admissible_brakes_at_the_limits_along_the_current_arc():
    # Boxed in at speed: everything ahead is blocked within the horizon.
    world = World(discs=[(0.75, 0.0, 0.3)], walls=[((0.9, -5), (0.9, 5))])
    out = step_once("dwa", world, (0.0, 0.0, 0.0), (1.0, 0.3), (5.0, 0.0))
    assert out.status == Status.NO_ADMISSIBLE
    v = 1.0 - 0.4 * 0.1
    assert out.v == pytest.approx(v) and out.w == pytest.approx(0.3 * v / 1.0)  # ω/v kept: same arc
    assert "admissible" in out.reason
    # The braking rollout stays on the arc of radius v/ω = 1/0.3 m round (0, 1/0.3).
    r = 1.0 / 0.3
    assert np.hypot(out.trajectory[:, 0], out.trajectory[:, 1] - r) == pytest.approx(r, abs=0.02)
    # Slower than ω allows to keep (radius below vb/ωb): ω still falls at most by ωb·Δt.
    vv, ww = window.brake_command(0.1, 0.5, LIM, 0.1, keep_curvature=True)
    assert vv == pytest.approx(0.06) and ww == pytest.approx(0.5 - math.radians(80) * 0.1)


def test_passes_a_gap_of_one_and_a_half_diameters():
    gap = 1.5 * 2 * R
    half = gap / 2
    world = World(walls=[((2.0, half), (2.0, 5.0)), ((2.0, -half), (2.0, -5.0))])
    ctrl = make_controller("dwa")
    poses, outs = simulate(ctrl, world, (0.0, 0.0, 0.0), (4.0, 0.0), seconds=40.0)
    assert outs[-1].status == Status.GOAL_REACHED
    assert world.clearance(poses[:, :2], R).min() > 0.0


# -- IDWA (Sec. 5) -----------------------------------------------------------------------------

def test_gap_formula_26():
    assert density.gap(np.array([3.0]), np.array([4.0]), np.array([0.0]), np.array([math.pi / 2]))[0] == pytest.approx(5.0)


def test_xi_falls_near_dense_obstacles_and_is_max_in_the_open():
    cfg = ControllerConfig()
    open_out = step_once("idwa", World(), (0, 0, 0), (0.5, 0), (8, 0), [(0, 0), (8, 0)])
    assert open_out.xi == pytest.approx(cfg.speed_weight)
    clutter = World(discs=[(1.0, 0.5, 0.15), (1.0, -0.2, 0.15), (1.2, 1.1, 0.15), (1.1, -0.9, 0.15)])
    near = step_once("idwa", clutter, (0, 0, 0), (0.5, 0), (8, 0), [(0, 0), (8, 0)])
    far = step_once("idwa", clutter, (-1.0, 0, 0), (0.5, 0), (8, 0), [(-1, 0), (8, 0)])
    assert cfg.xi_min <= near.xi < far.xi < cfg.speed_weight


def test_adaptive_weight_formula_29():
    assert density.adaptive_weight(2.0, 2.0, 0.1, 1.0) == pytest.approx(1.0)
    assert density.adaptive_weight(0.0, 2.0, 0.1, 1.0) == pytest.approx(0.1)
    assert density.adaptive_weight(1.0, 2.0, 0.1, 1.0) == pytest.approx(0.1 + 0.9 * math.sin(math.pi / 4))
    assert density.adaptive_weight(math.inf, 2.0, 0.1, 1.0) == 1.0


def test_offset_term_pulls_toward_the_path():
    # Robot 0.6 m left of a straight path, heading along it; the goal ahead far away.
    path = [(0.0, 0.0), (20.0, 0.0)]
    pose, vel = (0.5, 0.6, 0.0), (0.5, 0.0)
    with_mis = step_once("idwa", World(), pose, vel, None, path)
    without = step_once("idwa", World(), pose, vel, None, path, config=ControllerConfig(path_offset=False))
    assert "path_offset" in with_mis.critics and "path_offset" not in without.critics
    a, _ = simulate(make_controller("idwa"), World(), pose, None, path, seconds=10.0, vel=vel)
    b, _ = simulate(make_controller("idwa", ControllerConfig(path_offset=False)), World(), pose, None, path,
                    seconds=10.0, vel=vel)
    assert abs(a[-1, 1]) < abs(b[-1, 1]) - 0.02  # nearer the path y = 0


def test_resampled_path_distance():
    assert resample(np.array([[0.0, 0.0], [1.0, 0.0]]), 0.05).shape[0] == 21
    gp = GlobalPath([(0, 0), (1, 0), (1, 1)], 0.05)
    assert gp.distance(np.array([[0.5, 0.3], [1.2, 0.5]])) == pytest.approx([0.3, 0.2])


@pytest.mark.parametrize("segments", [1, 2, 6, 30, 33, 300])
def test_path_distance_is_the_nearest_resampled_point_to_the_bit(segments):
    """Mis (30)-(32) reads the distance to the densely resampled path. Computed per segment (a
    wolfnav plan's few) or by a KD-tree (a dense path of many poses), it is that of a brute-force
    search over every resampled point, bit for bit, zero-length segments and points on samples too."""
    rng = np.random.default_rng(segments)
    for spread in (0.02, 0.3, 3.0):
        nodes = np.cumsum(rng.normal(0.0, spread, (segments + 1, 2)), axis=0)
        if segments > 2:
            nodes[2] = nodes[1]
        gp = GlobalPath(nodes, 0.05)
        q = nodes[segments // 2] + rng.uniform(-3.0, 3.0, (200, 2))
        q[:5] = gp.dense[rng.integers(0, len(gp.dense), 5)]
        dx = q[:, None, 0] - gp.dense[None, :, 0]
        dy = q[:, None, 1] - gp.dense[None, :, 1]
        brute = np.sqrt(dx * dx + dy * dy).min(axis=1)
        assert np.array_equal(gp.distance(q), brute)
        assert (gp.tree is not None) == (segments > 32)


def test_no_admissible_brake_holds_its_rate_and_arc_when_odometry_lags():
    # Chaos run 41: rebuilt each tick from odometry that lagged the last command, the brake fell
    # 0.036 m/s per tick instead of vb·Δt = 0.04 and its curvature decayed (the robot straightened
    # toward the disc it was turning round). Here odometry is always b·0.01 above the last command.
    # The arc held here is the committed one (brake_steering off; with it on the arc may bend, next test).
    world = World(discs=[(0.75, 0.0, 0.3)], walls=[((0.9, -5), (0.9, 5))])
    ctrl = make_controller("dwa", ControllerConfig(brake_steering=False))
    b, dt = LIM.max_decel_mps2, 0.1
    vel = (1.0, 0.3)
    outs = []
    for k in range(12):
        t = dt * k
        out = ctrl.step(Input(t, (0.0, 0.0, 0.0), vel, world.scan((0.0, 0.0, 0.0), t), (5.0, 0.0)))
        assert out.status == Status.NO_ADMISSIBLE
        outs.append(out)
        vel = (out.v + b * 0.01, out.w)  # the base still b·10 ms short of the command; ω already there
    v0, k0 = outs[0].v, outs[0].w / outs[0].v
    assert v0 == pytest.approx(1.0 - b * dt) and k0 == pytest.approx(0.3)
    for k, out in enumerate(outs):
        assert out.v <= v0 - k * b * dt + 1e-9  # the full braking rate, whatever the lag
        assert out.w / out.v == pytest.approx(k0, rel=1e-12)  # the committed arc, not the measured ω/v


@pytest.mark.parametrize("steering", [True, False])
def test_a_brake_with_nothing_admissible_bends_onto_the_freest_arc(steering):
    # Chaos run 45 (real time, a 0.45 s stall under load): the robot came out of it within its
    # stopping distance of a wall and braked straight on into it. Here a disc 0.35 m right of the
    # line ahead, the robot at 1.2 m/s: 1.92 m to stop, nothing admissible from the first step.
    world = World(discs=[(1.5, -0.35, 0.3)])
    ctrl = make_controller("dwa", ControllerConfig(brake_steering=steering))
    ctrl._last_command = (1.2, 0.0)  # a controller that has been driving this
    pose, vel, poses, statuses = (0.0, 0.0, 0.0), (1.2, 0.0), [], []
    for k in range(25):
        out = ctrl.step(Input(0.1 * k, pose, vel, world.scan(pose, 0.1 * k), (5.0, 0.0)))
        statuses.append(out.status)
        pose, vel = step_base(pose, vel, (out.v, out.w), LIM, 0.1)
        poses.append(pose)
        if k < 3:
            assert out.status == Status.NO_ADMISSIBLE and out.v == pytest.approx(1.2 - LIM.max_decel_mps2 * 0.1 * (k + 1))
    least = world.clearance(np.array(poses)[:, :2], R).min()
    if steering:
        assert least > 0.05  # bent left, away from the disc, at the same braking rate
    else:
        assert least < -0.1  # the held straight arc runs into it


# -- fusion (Sec. 6) ---------------------------------------------------------------------------
# Chaos run 41's plan 1 (from the recording, sim 0.0 s): the launcher restarted the controller at 8.8 s,
# and its first step at 11.0 s had the robot at (5.43, 7.37) with this plan latched.
RUN41_PLAN1 = [(0.0, 0.0), (1.6595204372344161, 2.814209671112758), (3.9488785268543856, 5.849694797358757),
               (6.225039788712575, 8.081124114928649), (10.0, 10.0)]


def test_local_goals_start_after_the_robot_projection_on_a_path_taken_on_mid_run():
    # Starting at node 1, the restarted controller of run 41 steered for a node 5.9 m behind it and
    # looped round the map for 17 s. The first local goal is the node after the nearest path point.
    path = GlobalPath(RUN41_PLAN1, 0.05)
    goals = LocalGoals(path, 0.5, 1.5, (5.43, 7.37))
    assert goals.update((5.43, 7.37)) == 3
    assert goals.remaining_m((5.43, 7.37)) == pytest.approx(5.30, abs=0.05)
    assert LocalGoals(path, 0.5, 1.5, (0.0, 0.0)).update((0.0, 0.0)) == 1  # a plan from the pose: node 1
    assert LocalGoals(path, 0.5, 1.5, (0.3, -0.1)).update((0.3, -0.1)) == 1
    assert LocalGoals(path, 0.5, 1.5, (3.9488785268543856, 5.849694797358757)).index == 3  # on node 2: past it
    assert LocalGoals(path, 0.5, 1.5, (12.0, 11.0)).index == 4  # beyond the goal: the goal
    # the controller adopting it mid-run: local goal node 3
    out = step_once("idwa", World(), (5.43, 7.37, 0.796), (0.62, 0.0), None, RUN41_PLAN1, t=11.0)
    assert out.local_goal == pytest.approx(RUN41_PLAN1[3])



def test_local_goal_switching_by_radius_and_by_passing():
    goals = LocalGoals(GlobalPath([(0, 0), (2, 0), (2, 2), (4, 2)], 0.05), 0.5, 1.5)
    assert goals.update((1.0, 0.0)) == 1
    assert goals.update((1.6, 0.0)) == 2  # within 0.5 m of (2, 0)
    goals2 = LocalGoals(GlobalPath([(0, 0), (2, 0), (2, 2)], 0.05), 0.5, 1.5)
    assert goals2.update((2.8, 0.2)) == 2  # beyond (2, 0) along the segment, 0.82 m from it


def test_carries_on_through_key_nodes_without_stopping():
    path = [(0.0, 0.0), (2.0, 0.0), (4.0, 1.0), (6.0, 1.0)]
    ctrl = make_controller("idwa")
    poses, outs = simulate(ctrl, World(), (0.0, 0.0, 0.0), None, path, seconds=40.0)
    assert outs[-1].status == Status.GOAL_REACHED
    seen = [o.local_goal for o in outs]
    i2 = seen.index((4.0, 1.0))
    i3 = seen.index((6.0, 1.0))
    assert min(o.v for o in outs[i2 - 3:i2 + 3]) > 0.3  # no stop at the switch
    assert min(o.v for o in outs[i3 - 3:i3 + 3]) > 0.3
    assert outs[-1].v == 0.0 and outs[-1].w == 0.0


def test_goal_checker():
    assert goal_reached((1.0, 1.2), (1.0, 1.0), 0.25) and not goal_reached((1.0, 1.3), (1.0, 1.0), 0.25)
    out = step_once("dwa", World(), (1.0, 1.1, 0.0), (0.3, 0.1), (1.0, 1.0))
    assert out.status == Status.GOAL_REACHED and out.v == 0.0 and out.w == 0.0


def test_dwa_heads_for_the_goal_and_ignores_the_path():
    a = step_once("dwa", World(), (0, 0, 0), (0.5, 0), (5, 5), [(0, 0), (5, -5), (5, 5)])
    b = step_once("dwa", World(), (0, 0, 0), (0.5, 0), (5, 5), None)
    assert (a.v, a.w) == (b.v, b.w) and a.w > 0


# -- statuses, recovery, determinism -----------------------------------------------------------

def test_no_plan_and_stale_input():
    world = World()
    assert step_once("idwa", world, (0, 0, 0), (0.5, 0), (5, 0), None).status == Status.NO_PLAN
    assert step_once("dwa", world, (0, 0, 0), (0.5, 0), None, None).status == Status.NO_PLAN
    ctrl = make_controller("dwa")
    out = ctrl.step(Input(5.0, (0, 0, 0), (0.5, 0.0), world.scan((0, 0, 0), 3.0), (5, 0)))
    assert out.status == Status.STALE_INPUT and out.v == pytest.approx(0.46)


def test_stuck_triggers_rotation_and_replan_request():
    # A cup the robot faces: the goal is straight behind its bottom.
    world = World(walls=[((1.0, -1.0), (1.0, 1.0)), ((1.0, 1.0), (-0.6, 1.0)), ((1.0, -1.0), (-0.6, -1.0))])
    ctrl = make_controller("dwa")
    poses, outs = simulate(ctrl, world, (0.0, 0.0, 0.0), (4.0, 0.0), seconds=30.0)
    statuses = [o.status for o in outs]
    assert Status.RECOVERING in statuses
    first = statuses.index(Status.RECOVERING)
    assert outs[first].replan_requested and outs[first].v <= 0.04 + 1e-9
    assert world.clearance(poses[:, :2], R).min() > 0.0


# A cup the robot faces from inside, 0.046 m off its bottom (inside the 0.05 m safety margin, where
# chaos run 27 stopped off a wall), the goal beyond. The planner's map lacks the cup: every replan is
# the straight route again, from the pose of the request, its middle node a little different each
# time (another GSGWO seed). Before: the plan answering each recovery's request reset the count and
# ended the rotation at the next step; "ok, best of 21 admissible" at v = 0 and "recovery 1" every
# 5 s for as long as the run lasted.
CUP = World(walls=[((1.0, -0.6), (1.0, 0.6)), ((1.0, 0.6), (-0.6, 0.6)), ((1.0, -0.6), (-0.6, -0.6))])
CUP_START = (1.0 - R - 0.046, 0.0, 0.0)


def cup_replan(pose, n):
    return [(pose[0], pose[1]), (2.0, 0.02 * (n % 3) - 0.02), (3.0, 0.0)]


def recovery_starts(outs) -> list[tuple[int, int]]:
    """(step, recovery number) of every recovery started."""
    return [(k, int(o.reason.split("recovery ")[1].split()[0])) for k, o in enumerate(outs)
            if o.status == Status.RECOVERING and "progress in" in o.reason]


def test_recoveries_asking_for_new_plans_still_escalate_to_stuck():
    ctrl = make_controller("idwa")
    cfg = ctrl.config
    poses, outs = simulate(ctrl, CUP, CUP_START, (3.0, 0.0), cup_replan(CUP_START, 0), seconds=60.0,
                           replan=cup_replan)
    starts = recovery_starts(outs)
    assert [n for _, n in starts] == list(range(1, cfg.max_recoveries + 1))
    for k, _ in starts:  # each ran to its end: braked, then turned in place, not cut off by the plan it asked for
        run = next((i for i, o in enumerate(outs[k:]) if o.status != Status.RECOVERING), len(outs) - k)
        assert run >= 20
        turned = np.sum(np.abs(np.diff(np.unwrap(poses[k:k + run + 1, 2]))))
        assert turned >= cfg.recovery_turn_rad - 0.05
    stuck = [o.status == Status.STUCK for o in outs].index(True)
    assert stuck * cfg.control_period_s < 45.0  # 5 s windows and three turns, not forever
    assert all(o.status == Status.STUCK for o in outs[stuck:])  # new plans (one per request) do not lift it
    assert all(not o.replan_requested for o in outs[stuck:])
    assert outs[-1].v == 0.0 and outs[-1].w == 0.0
    assert np.ptp(poses[stuck + 30:, :2], axis=0).max() < 1e-9  # halted there
    assert CUP.clearance(poses[:, :2], R).min() > 0.04  # no contact, never nearer than it started (slack aside)


def test_a_recovery_started_at_speed_halts_on_its_arc_before_it_turns():
    # stalled while still rolling (an orbit round a disc at 0.8 m/s): turning while braking would bend
    # the path somewhere no step has checked; the arc the last step chose is the one to stop on
    from _ctrlworld import step_base
    from wolfnav.controller.recovery import RotateRecovery
    rec = RotateRecovery(LIM, 0.1, math.pi / 2, 8.0)
    pose, vel = (0.0, 0.0, 0.0), (0.8, 0.2)
    rec.start(0.0, 0.0, -1.0)  # the freer side is to the right, against the arc
    poses, vels = [pose], [vel]
    for k in range(100):
        cmd = rec.step(0.1 * k, pose[2], *vel)
        if not rec.active:
            break
        pose, vel = step_base(pose, vel, cmd, LIM, 0.1)
        poses.append(pose)
        vels.append(vel)
    vels = np.array(vels)
    rolling = np.flatnonzero(vels[:, 0] > 1e-9)
    assert np.allclose(vels[rolling, 1] / vels[rolling, 0], 0.25)  # ω/v kept: the same arc down to the halt
    halt = rolling[-1] + 1
    assert halt * 0.1 == pytest.approx(0.8 / LIM.max_decel_mps2, abs=0.11)
    assert np.all(vels[halt:, 0] == 0.0) and vels[halt:, 1].min() < -0.5  # then in place, to the right
    turned = np.sum(np.abs(np.diff(np.unwrap(np.array(poses)[halt:, 2]))))
    assert turned >= math.pi / 2 - 0.05


def test_a_new_plan_is_no_progress_but_ground_covered_is():
    from wolfnav.controller.recovery import ProgressMonitor
    pm = ProgressMonitor(5.0, 0.1)
    assert not pm.update(0.0, 10.0)
    assert not pm.update(4.0, 9.95)
    pm.rebase(-3.0)  # a shorter route from the same pose: no progress, the clock runs on
    assert not pm.progressed and pm.update(5.0, 6.95)  # 5 s since the mark, 0.05 m past it
    pm.restart(5.0)  # after a recovery: a new window from where the robot is, the best kept
    assert not pm.update(5.1, 7.5)  # worse than before the recovery: that is where the window starts
    assert not pm.update(9.0, 7.45)
    assert pm.update(10.1, 7.45) and not pm.progressed  # 5 s from the restart without 0.1 m
    pm.restart(10.1)
    assert not pm.update(10.2, 7.45)
    assert not pm.update(11.0, 7.3) and not pm.progressed  # progress in the window, not past the best
    assert not pm.update(12.0, 6.85) and pm.progressed  # 0.1 m past the best (7.0): progress


def test_a_slide_back_while_braking_is_not_a_stall_in_every_window_after_it():
    # chaos run 32: the controller restarted, nothing admissible, the robot braked 3 m away from its
    # best. With one mark (the best), every 5 s window after that counted as stalled until the robot
    # was back, and recoveries fired while it was driving toward the goal at full speed.
    from wolfnav.controller.recovery import ProgressMonitor
    pm = ProgressMonitor(5.0, 0.1)
    assert not pm.update(0.0, 10.0)
    assert pm.update(5.0, 13.0)  # slid back: stalled once, a recovery runs
    pm.restart(6.0)
    stalls = [pm.update(6.0 + 0.1 * k, 13.0 - 0.05 * k) for k in range(1, 60)]  # 0.5 m/s back toward it
    assert not any(stalls) and not pm.progressed  # progressing, though not yet past the best
    assert not pm.update(13.0, 9.85) and pm.progressed


def test_same_inputs_same_outputs():
    world = World(discs=[(1.5, 0.2, 0.4), (2.5, -0.8, 0.3)])
    a = step_once("idwa", world, (0, 0, 0.1), (0.6, 0.1), (5, 0), [(0, 0), (2, -1), (5, 0)], t=1.0)
    b = step_once("idwa", world, (0, 0, 0.1), (0.6, 0.1), (5, 0), [(0, 0), (2, -1), (5, 0)], t=1.0)
    assert (a.v, a.w, a.status) == (b.v, b.w, b.status)
    assert np.array_equal(a.trajectory, b.trajectory) and a.critics == b.critics


def test_make_controller_by_name():
    with pytest.raises(ValueError):
        make_controller("teb")
    names = [c.name for c in make_controller("idwa", ControllerConfig(adaptive_speed=False)).critics]
    assert names == ["heading", "clearance", "speed", "path_offset"]


# -- goal approach and key-node reach (rules beyond the paper; README) -------------------------

def test_approach_speed_brakes_for_the_goal_and_turns_into_it():
    reach = 0.125
    assert window.approach_speed((0, 0, 0), (5.0, 0.0), reach, LIM, 1.5) == pytest.approx(math.sqrt(0.8 * 4.875))
    # 1 m off, 60° to the left: the arc into it has radius 1/(2 sin 60°); v <= ωmax · that
    cap = window.approach_speed((0, 0, 0), (0.5, math.sqrt(3) / 2), reach, LIM, 1.5)
    assert cap == pytest.approx(math.radians(30) / (2 * math.sin(math.radians(60))))
    assert window.approach_speed((0, 0, 0), (-0.5, 0.3), reach, LIM, 1.5) == 0.0  # behind: turn first
    assert window.approach_speed((0, 0, 0), (-5.0, 0.3), reach, LIM, 1.5) > 1.0  # far: braking only


@pytest.mark.parametrize("name", ["dwa", "idwa"])
def test_goal_approach_converges_beside_a_disc_without_circling(name):
    # paper-dyn-2's end: a disc r 0.35 at (9, 9.2), 1.3 m from the goal (10, 10), arriving fast
    # and at an angle.
    world = World(discs=[(9.0, 9.2, 0.35)])
    goal = (10.0, 10.0)
    path = [(6.0, 8.0), (9.3, 8.4), goal]
    ctrl = make_controller(name)
    poses, outs = simulate(ctrl, world, (6.0, 8.0, 0.0), goal, path, seconds=25.0, vel=(1.2, 0.0))
    assert outs[-1].status == Status.GOAL_REACHED
    d = np.hypot(poses[:, 0] - goal[0], poses[:, 1] - goal[1])
    assert d[-1] <= 0.25
    near = np.flatnonzero(d < 1.0)
    turned = np.sum(np.abs(np.diff(np.unwrap(poses[near[0]:, 2]))))
    assert turned < math.pi  # no orbit round the goal
    assert len(outs) * 0.1 < 12.0  # about 4.2 m, then braking and turning in: not the 30 s of circling seen
    assert world.clearance(poses[:, :2], R).min() > 0.1 - 0.03
    assert not any(o.status in (Status.RECOVERING, Status.STUCK) for o in outs)


def test_no_stall_short_of_a_key_node_before_a_sharp_turn():
    # paper-s1 with the plan of a run: the robot slowed to a halt 0.52 m before a key node, because
    # rollouts reaching it were judged toward the next node (45° off) and those stopping short were not.
    path = [(0.0, 0.0), (2.76, 0.67), (5.56, 3.36), (8.0, 5.8)]
    world = World(walls=[((1.9, 1.4), (3.1, 1.4))])  # the box above the node
    ctrl = make_controller("idwa")
    poses, outs = simulate(ctrl, world, (0.0, 0.0, 0.0), None, path, seconds=30.0)
    assert outs[-1].status == Status.GOAL_REACHED and len(outs) * 0.1 < 16.0
    assert not any(o.status == Status.RECOVERING for o in outs)
    i = [o.local_goal for o in outs].index((5.56, 3.36))
    assert min(o.v for o in outs[i - 5:i + 5]) > 0.3
