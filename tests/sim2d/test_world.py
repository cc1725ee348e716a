"""The Sim: determinism, collisions from pymunk contacts, goal, time."""
from __future__ import annotations

import math

import numpy as np
import pytest

from wolfnav.world.robot import Lidar, RobotLimits
from wolfnav.world.scenario import load_scenario
from wolfnav.sim2d.world import STEP_S, Collision, Sim

FAST = RobotLimits(max_accel_mps2=100.0, max_decel_mps2=100.0)  # reaches a command within one step


def drive(sim, commands):
    """Apply (v, w, steps) segments, re-sending the command every 0.1 s as a controller would."""
    for v, w, steps in commands:
        for k in range(steps):
            if k % 10 == 0:
                sim.set_command(v, w)
            sim.step()


def trace(seed):
    sc = load_scenario("paper-dyn-6")
    sc = type(sc)(**{**sc.__dict__, "lidar": Lidar(noise_std_m=0.01)})
    sim = Sim(sc, seed=seed)
    poses, scans = [], []
    for k in range(600):
        if k % 10 == 0:
            sim.set_command(0.8 + 0.3 * math.sin(k / 50), 0.4 * math.cos(k / 70))
            scans.append(sim.scan())
        sim.step()
        poses.append(sim.pose)
    return poses, np.array(scans), list(sim.collisions)


def test_same_inputs_give_bit_identical_runs():
    a, b = trace(3), trace(3)
    assert a[0] == b[0]  # tuples of floats compared exactly
    assert np.array_equal(a[1], b[1])
    assert a[2] == b[2]
    assert not np.array_equal(a[1], trace(4)[1])  # the seed drives the lidar noise only
    assert trace(4)[0] == a[0]


def test_driving_into_a_disc_is_one_collision_at_the_contact_time(scenario_factory):
    sc = scenario_factory(obstacles=[dict(kind="circle", center=(2.0, 0.0), radius_m=0.5)],
                          heading=0.0, limits=FAST)
    sim = Sim(sc)
    drive(sim, [(1.0, 0.0, 300)])  # 3 s at 1 m/s: contact when x reaches 2 - 0.5 - 0.2 = 1.3
    assert len(sim.collisions) == 1
    hit = sim.collisions[0]
    assert hit.other == 0
    assert hit.t == pytest.approx(1.3, abs=2 * STEP_S)
    assert sim.pose[0] == pytest.approx(3.0, abs=1e-9)  # kinematic: it drove through, the count is the verdict


def test_wall_and_moving_obstacle_collisions_are_labelled(scenario_factory):
    sc = scenario_factory(obstacles=[dict(kind="box", center=(-3.0, 2.0), size=(0.5, 0.5), velocity=(0.0, -1.0))],
                          heading=0.0, bounds=(-4.0, -4.0, 2.0, 4.0), limits=FAST)
    sim = Sim(sc)
    sim.advance(5.0)  # the robot stands still; the box passes it at x = -3, 2.75 m clear
    assert sim.collisions == []
    sc2 = scenario_factory(obstacles=[dict(kind="box", center=(0.0, 2.0), size=(0.5, 0.5), velocity=(0.0, -1.0))],
                           heading=0.0, bounds=(-4.0, -4.0, 2.0, 4.0), limits=FAST)
    sim = Sim(sc2)
    sim.advance(0.5)
    # The box's lower face (2 - 0.25 - t) meets the robot's top (0.2) at t = 1.55 s.
    sim.advance(1.5)
    assert [c.other for c in sim.collisions] == [0]
    assert sim.collisions[0].t == pytest.approx(1.55, abs=2 * STEP_S)
    drive(sim, [(1.0, 0.0, 300)])  # east into the wall at x = 2: contact at x = 1.8
    assert [c.other for c in sim.collisions][-1] == "wall"
    assert isinstance(sim.collisions[-1], Collision)


def test_reached_goal_and_clearance(scenario_factory):
    sc = scenario_factory(goal=(2.0, 0.0), obstacles=[dict(kind="circle", center=(1.0, 1.0), radius_m=0.3)],
                          limits=FAST)
    sim = Sim(sc)
    assert sim.pose == (0.0, 0.0, 0.0)  # heading defaults to facing the goal
    assert not sim.reached_goal()
    assert sim.clearance_m() == pytest.approx(math.sqrt(2) - 0.3 - 0.2)
    drive(sim, [(1.0, 0.0, 176)])  # 1.76 m: within 0.25 of the goal
    assert sim.reached_goal()
    assert sim.distance_to_goal_m() == pytest.approx(0.24, abs=0.011)
    assert sim.clearance_m() == pytest.approx(math.hypot(0.76, 1.0) - 0.5, abs=0.02)


def test_time_is_a_step_count():
    sim = Sim(load_scenario("paper-s2"))
    assert sim.t == 0.0
    assert sim.advance(0.1) == 10
    assert sim.advance(12.33) == 1233
    assert sim.t == 1243 * STEP_S  # a product, not a sum of 1243 rounded steps


def test_set_command_ignores_non_finite(scenario_factory):
    sim = Sim(scenario_factory(heading=0.0))
    assert not sim.set_command(math.nan, 0.0)
    assert sim.base.ignored_commands == 1
    sim.advance(1.0)
    assert sim.pose == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("velocity", [None, (0.0, 0.0)])
def test_contact_with_a_turned_box_begins_where_its_corner_is(scenario_factory, velocity):
    # A unit square at (2, 0) turned 45° (static, or kinematic standing still): its corner at
    # x = 2 - √½ meets the robot's front (x + 0.2) after 2 - √½ - 0.2 m at 1 m/s.
    sc = scenario_factory(obstacles=[dict(kind="box", center=(2.0, 0.0), size=(1.0, 1.0), angle_rad=math.pi / 4,
                                          velocity=velocity)], heading=0.0, limits=FAST)
    sim = Sim(sc)
    drive(sim, [(1.0, 0.0, 200)])
    assert [c.other for c in sim.collisions] == [0]
    assert sim.collisions[0].t == pytest.approx(2.0 - math.sqrt(0.5) - 0.2, abs=2 * STEP_S)
