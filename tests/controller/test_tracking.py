"""Values of the moving-obstacle tracker and of motion prediction in the controller (ours, beyond
the paper), on analytic worlds: ray-cast scans of discs and walls, no simulator, no ground truth
in the controller."""
from __future__ import annotations

import math

import numpy as np
import pytest

from _ctrlworld import World, simulate
from wolfnav.controller import ControllerConfig, Input, make_controller
from wolfnav.controller import density, tracking
from wolfnav.errors import InputError

R = 0.2
ROOM = [((-1.0, -4.0), (12.0, -4.0)), ((12.0, -4.0), (12.0, 4.0)), ((12.0, 4.0), (-1.0, 4.0)),
        ((-1.0, 4.0), (-1.0, -4.0))]


def returns(world: World, pose, t: float) -> density.Returns:
    s = world.at(t).scan(pose, t)
    return density.returns_from_scan(s.ranges, s.angle_min, s.angle_increment, s.range_min, s.range_max)


def test_velocity_of_a_crossing_disc_within_ten_percent_after_a_few_scans():
    # A disc r 0.3 crossing at 0.3 m/s 3.5 m ahead of a robot driving at 0.5 m/s, in a walled room
    # with a static disc: after 1 s of scans its velocity is within 10 %, and it is the only one moving.
    world = World(discs=[(3.0, -2.0, 0.5)], walls=ROOM, movers=[(5.0, 1.5, 0.3, 0.0, -0.3)])
    tr = tracking.Tracker()
    for k in range(12):
        t = 0.1 * k
        pose = (0.5 * t, 0.0, 0.0)
        seen = tr.update(t, pose, returns(world, pose, t))
    assert len(seen.moving) == 1
    m = seen.moving[0]
    assert np.hypot(m.velocity[0] - 0.0, m.velocity[1] + 0.3) <= 0.1 * 0.3
    # its center near the disc's, and the disc round every return it came from
    truth = (5.0, 1.5 - 0.3 * 1.1)
    assert math.hypot(m.center[0] - truth[0], m.center[1] - truth[1]) < 0.15
    assert 0.25 <= m.radius_m <= 0.5
    assert seen.moving_mask.sum() >= 3


def test_walls_and_discs_stay_static_while_the_robot_drives_and_turns_past():
    # Everything static: a robot driving 1.2 m/s along, then turning, past discs (beside and ahead)
    # and walls; the drift of their visible sides must never read as motion.
    world = World(discs=[(2.0, 1.0, 0.6), (4.6, -0.9, 0.7), (6.0, 1.6, 0.3), (8.0, -0.2, 0.4)], walls=ROOM)
    tr = tracking.Tracker()
    x, y, th = 0.0, 0.0, 0.0
    for k in range(80):
        t = 0.1 * k
        w = 0.0 if k < 40 else 0.4
        x, y, th = x + 1.2 * math.cos(th) * 0.1, y + 1.2 * math.sin(th) * 0.1, th + w * 0.1
        seen = tr.update(t, (x, y, th), returns(world, (x, y, th), t))
        assert seen.moving == [], f"t={t:.1f}: {seen.moving}"


def test_a_stopping_mover_becomes_static_and_time_going_back_resets():
    world = World(walls=ROOM, movers=[(4.0, 1.0, 0.3, -0.4, 0.0)])
    tr = tracking.Tracker()
    for k in range(10):
        seen = tr.update(0.1 * k, (0.0, 0.0, 0.0), returns(world, (0.0, 0.0, 0.0), 0.1 * k))
    assert len(seen.moving) == 1
    halted = World(discs=[(4.0 - 0.4 * 0.9, 1.0, 0.3)], walls=ROOM)
    for k in range(10, 30):
        seen = tr.update(0.1 * k, (0.0, 0.0, 0.0), returns(halted, (0.0, 0.0, 0.0), 0.1 * k))
    assert seen.moving == []
    seen = tr.update(0.0, (0.0, 0.0, 0.0), returns(world, (0.0, 0.0, 0.0), 0.0))
    assert seen.moving == [] and len(tr._tracks) == seen.clusters


def test_predicted_clearance_moves_the_disc_along_its_velocity():
    # A track 2 m ahead moving toward the robot at 0.5 m/s: the robot standing still is 2 - 0.5 τ - r away.
    m = tracking.MovingObstacle((3.0, 1.0), 0.3, (-0.5 * math.cos(0.5), -0.5 * math.sin(0.5)), 0)
    pose = (3.0 - 2.0 * math.cos(0.5), 1.0 - 2.0 * math.sin(0.5), 0.5)  # world pose; the track on its heading
    tau = 0.1 * np.arange(31)
    d = tracking.predicted_clearance(np.zeros((1, 31, 2)), tau, [m], pose)
    assert d[0] == pytest.approx(2.0 - 0.5 * tau - 0.3)
    assert np.all(np.isinf(tracking.predicted_clearance(np.zeros((2, 31, 2)), tau, [], pose)))


def test_switch_defaults_and_validation():
    assert make_controller("idwa").tracker is not None
    assert make_controller("dwa").tracker is None  # the paper's Sec. 4 baseline does not predict
    assert make_controller("dwa", ControllerConfig(predict_motion=True)).tracker is not None
    assert make_controller("idwa", ControllerConfig(predict_motion=False)).tracker is None
    with pytest.raises(InputError):
        tracking.TrackerConfig(min_speed_mps=-0.1)
    with pytest.raises(InputError):
        ControllerConfig(predict_motion="yes")


@pytest.mark.parametrize("y0", [1.6, 1.9])
def test_prediction_avoids_a_disc_crossing_at_0_3_mps(y0):
    # Closed loop: a straight path (0, 0) -> (8, 0); a disc r 0.3 comes down x = 4 at 0.3 m/s,
    # timed to meet the accelerating robot there. Without prediction the robot sees it as static
    # each step, too late to brake at 0.4 m/s², and hits it; with prediction it passes clear.
    world = World(walls=[((-1.0, -3.0), (10.0, -3.0)), ((-1.0, 3.5), (10.0, 3.5))],
                  movers=[(4.0, y0, 0.3, 0.0, -0.3)])
    path = [(0.0, 0.0), (8.0, 0.0)]
    least = {}
    for on in (True, False):
        ctrl = make_controller("idwa", ControllerConfig(predict_motion=on))
        poses, outs = simulate(ctrl, world, (0.0, 0.0, 0.0), None, path, seconds=40.0)
        least[on] = min(float(world.at(0.1 * k).clearance(poses[k, :2], R)) for k in range(len(poses)))
        if on:
            assert outs[-1].status == "goal_reached"
            assert any(o.moving for o in outs)
    assert least[True] > 0.1
    assert least[False] < 0.0 < least[True]


@pytest.mark.parametrize("hold", [True, False])
def test_braking_check_also_holds_a_track_still_where_it_is(hold):
    # The robot at 1 m/s follows a disc moving away at 1 m/s (and drifting across, so that it takes
    # space seen free), 1.2 m surface to surface: going on at its velocity it is never reached, but it
    # may stop or turn back (a patrol's waypoint), and the robot needs 1.35 m to brake. With the stop
    # hypothesis full speed straight on is not admissible.
    world = World(walls=ROOM, movers=[(1.7, -0.45, 0.3, 1.0, 0.3)])
    # never pass; the turn-back hypothesis (next test) off, so that the stop hypothesis is tested alone
    ctrl = make_controller("idwa", ControllerConfig(stop_hypothesis=hold, pass_margin_m=100.0,
                                                    turn_back_hypothesis=False))
    path = [(0.0, 0.0), (11.0, 0.0)]
    for k in range(15):
        t = 0.1 * k
        pose = (1.0 * t, 0.0, 0.0)
        out = ctrl.step(tracking_input(world, pose, t, path))
    assert out.moving and out.moving[0].velocity[0] == pytest.approx(1.0, abs=0.1)
    c = out.candidates
    fast = (c.v >= 1.0) & (np.abs(c.w) < 1e-9)
    assert fast.any()
    assert not c.admissible[fast].any() if hold else c.admissible[fast].all()
    with pytest.raises(InputError):
        ControllerConfig(stop_hypothesis=1)


@pytest.mark.parametrize("turn", [True, False])
def test_braking_check_also_runs_a_track_back_the_way_it_came(turn):
    # The robot at 1 m/s along y = 0; a disc just crossed its line 1.6 m ahead and moves off at
    # 0.4 m/s. Going on at its velocity it never comes back, and held still it is out of reach, but a
    # patrol turns round at its waypoint: full speed straight on halts (1.35 m) where the disc would be
    # if it came back now (paper-dyn-2 seed 5: halted so in a patrol's lane, the robot was run into).
    world = World(walls=ROOM, movers=[(3.0, -0.5, 0.3, 0.0, -0.4)])
    ctrl = make_controller("idwa", ControllerConfig(turn_back_hypothesis=turn, pass_margin_m=100.0,
                                                    evade_escape=False))
    path = [(0.0, 0.0), (11.0, 0.0)]
    for k in range(15):
        t = 0.1 * k
        out = ctrl.step(tracking_input(world, (1.0 * t, 0.0, 0.0), t, path))
    assert out.moving and out.moving[0].velocity[1] == pytest.approx(-0.4, abs=0.05)
    c = out.candidates
    fast = (c.v >= 1.0) & (np.abs(c.w) < 1e-9)
    assert fast.any()
    assert not c.admissible[fast].any() if turn else c.admissible[fast].all()
    with pytest.raises(InputError):
        ControllerConfig(turn_back_hypothesis="yes")


@pytest.mark.parametrize("margin", [0.3, 100.0])
def test_goes_on_through_rather_than_stopping_in_a_tracks_way(margin):
    # The robot at 1.2 m/s; a disc comes down 2.1 m ahead at 0.5 m/s, 2.9 m off the robot's line. Every
    # braking path (1.9 m) ends in its lane and is run into; held on at 1.2 m/s the robot is across
    # long before the disc gets there. With pass_margin_m 0.3 it goes on through, with a margin no
    # pair can keep (and no way out counted: the next test) it evades (brakes).
    world = World(walls=ROOM, movers=[(3.8, 3.6, 0.3, 0.0, -0.5)])
    ctrl = make_controller("idwa", ControllerConfig(pass_margin_m=margin, evade_escape=False))
    path = [(0.0, 0.0), (11.0, 0.0)]
    for k in range(15):
        t = 0.1 * k
        out = ctrl.step(tracking_input(world, (1.2 * t, 0.0, 0.0), t, path, v=1.2))
    assert out.moving
    if margin < 1.0:
        assert out.status == "ok" and "going on through" in out.reason and out.v >= 1.1
    else:
        assert out.status == "no_admissible" and "evading" in out.reason


@pytest.mark.parametrize("escape", [True, False])
def test_with_every_braking_path_run_into_a_pair_whose_way_out_meets_nothing_goes_on(escape):
    # The scene above with going on through ruled out (pass margin 100 m): every braking path halts in
    # the disc's lane. Counting each pair's way out (held, then accelerated on its arc), the robot goes
    # on at speed and is across before the disc comes; on braking paths alone it evades, braking
    # (paper-dyn-4: halted so in a disc's lane, it was run into).
    world = World(walls=ROOM, movers=[(3.8, 3.6, 0.3, 0.0, -0.5)])
    ctrl = make_controller("idwa", ControllerConfig(pass_margin_m=100.0, evade_escape=escape))
    path = [(0.0, 0.0), (11.0, 0.0)]
    for k in range(15):
        t = 0.1 * k
        out = ctrl.step(tracking_input(world, (1.2 * t, 0.0, 0.0), t, path, v=1.2))
    if escape:
        assert out.status == "ok" and "going out on a way that meets nothing" in out.reason and out.v >= 1.1
    else:
        assert out.status == "no_admissible" and "evading" in out.reason


def tracking_input(world: World, pose, t: float, path, v: float = 1.0):
    return Input(t, pose, (v, 0.0), world.at(t).scan(pose, t), None, path)


def test_two_movers_merged_into_one_wide_cluster_are_each_cut_out():
    # A row of returns 2 m wide (a wall, or a box beside a disc), with two moving tracks' predicted
    # discs on it: each mover's returns become a cluster of their own. The second cut looks at the
    # label the first one made (it used to index a count taken before the first cut: IndexError,
    # every scan of paper-dyn-2 dropped by the controller while a box passed the patrolling disc).
    tracker = tracking.Tracker()
    for tid, x in ((1, 0.5), (2, 0.9)):
        k = tracking._Track(tid, t=[0.0], c=[(x, 1.0)], width=[0.3], radius_m=0.2, moving=True)
        k.velocity = np.array([0.3, 0.0])
        tracker._tracks.append(k)
    xy = np.stack([np.linspace(-1.0, 1.0, 41), np.full(41, 1.0)], axis=1)
    labels = tracker._split_merged(0.0, xy, np.zeros(41, dtype=int))
    near = lambda x: np.hypot(xy[:, 0] - x, xy[:, 1] - 1.0) <= 0.2 + tracker.config.split_margin_m
    first, second = labels[near(0.5) & ~near(0.9)], labels[near(0.9) & ~near(0.5)]
    assert len(np.unique(labels)) == 3 and (labels[~(near(0.5) | near(0.9))] == 0).all()
    assert len(set(first)) == len(set(second)) == 1
    assert first[0] != 0 and second[0] != 0 and first[0] != second[0]


def test_evading_brakes_off_a_movers_lane_toward_a_disc_it_halts_short_of():
    # The robot at 0.85 m/s; a disc ahead-left (0.7 m, its edge 0.45 m above the line at x = 2.4) and a
    # disc coming at 0.4 m/s along a lane whose edge is 0.05 m below the robot's. Held on, every pair
    # off the lane meets the static disc, so only pairs into the lane were left to evade on, and the
    # robot braked to a halt in it and was run into (paper-dyn-2, guided). Its braking paths halt
    # short of the disc: evading on those, nothing touches it (judged on the exact geometry).
    world = World(discs=[(2.4, 0.9, 0.7)], walls=ROOM, movers=[(5.0, -0.55, 0.3, -0.4, 0.0)])
    ctrl = make_controller("idwa", ControllerConfig())
    poses, outs = simulate(ctrl, world, (0.0, 0.0, 0.0), (11.0, 0.0), [(0.0, 0.0), (11.0, 0.0)], seconds=12.0,
                           vel=(0.85, 0.0))
    assert any("evading" in o.reason for o in outs)
    t = 0.1 * np.arange(len(poses))
    to_mover = np.hypot(poses[:, 0] - (5.0 - 0.4 * t), poses[:, 1] + 0.55) - 0.3 - 0.2
    assert to_mover.min() > 0.0 and world.clearance(poses[:, :2], 0.2).min() > 0.0
