"""Worlds of many obstacles (issue 18 item 10: 100,000 ran at 0.4 % of real time). Behaviour only:
whole-array positions, clearance, scans and markers are those of the per-obstacle functions, and
the movers far from the robot, left out of pymunk, still collide when they come."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from wolfnav.bench.perf_crowd import crowd
from wolfnav.schemas import codec
from wolfnav.schemas import messages as m
from wolfnav.world.geometry import bounds_clearance, obstacle_sdf
from wolfnav.sim2d.handler import SimHandler
from wolfnav.world.motion import obstacle_position
from wolfnav.sim2d.obstacle_markers import TYPE, markers
from wolfnav.sim2d.world import Sim


def full_scan(sim: Sim, rng) -> np.ndarray:
    """The scan cast against every obstacle, with the noise of `rng` (a copy of the sim's)."""
    return sim.lidar.scan(sim.pose, sim.shapes(), sim.scenario.bounds, rng)


def brute_clearance(sim: Sim) -> float:
    p = np.array(sim.pose[:2])
    d = min([float(bounds_clearance(p, sim.scenario.bounds))]
            + [float(obstacle_sdf(o, p, obstacle_position(o, sim.t))) for o in sim.scenario.obstacles])
    return d - sim.scenario.robot.radius_m


def test_a_100k_static_world_steps_and_scans_as_against_every_obstacle():
    sim = Sim(crowd(100_000, moving=0.0), seed=3)
    sim.set_command(0.4, 0.3)
    sim.advance(0.5)
    rng = copy.deepcopy(sim.rng)
    ranges = sim.scan()
    assert np.array_equal(ranges, full_scan(sim, rng))
    assert np.isfinite(ranges).any()
    assert sim.clearance_m() == brute_clearance(sim)
    assert sim.collisions == [] and sim.t == 0.5 and sim.pose[0] > 1.0
    payload = SimHandler(sim).obstacles_msg().payload
    assert codec.encode(TYPE, SimHandler(sim).obstacles_msg()) == payload
    assert int.from_bytes(payload[4:8], "little") == 100_000


@pytest.fixture(scope="module")
def moving_world():
    """3000 obstacles, half of them moving (velocity and patrols), packed around the robot."""
    sc = crowd(3000, moving=0.5, seed=7)
    return sc


def test_whole_array_positions_are_the_per_obstacle_ones_bit_for_bit(moving_world):
    sim = Sim(moving_world, seed=0)
    for t in (0.0, 0.01, 3.7, 123.456, 1e4 + 0.33):
        xy = sim.obstacles.positions(t)
        want = np.array([obstacle_position(o, t) for o in moving_world.obstacles])
        assert np.array_equal(xy, want), t


def test_scans_clearance_and_markers_match_the_per_obstacle_way_while_moving(moving_world):
    sim = Sim(moving_world, seed=1)
    handler = SimHandler(sim)
    sim.set_command(0.5, -0.4)
    for _ in range(5):
        sim.advance(0.3)
        rng = copy.deepcopy(sim.rng)
        assert np.array_equal(sim.scan(), full_scan(sim, rng))
        assert sim.clearance_m() == brute_clearance(sim)
        slow = codec.encode(TYPE, m.marker_array(markers(sim.t, moving_world.obstacles, sim.positions())))
        assert handler.obstacles_msg().payload == slow
    first = handler.obstacles_msg().markers[0]  # read in process: decoded from its bytes
    assert first.id == 0 and first.header.stamp.sec == 1


def test_a_mover_from_far_away_still_hits_the_robot(scenario_factory):
    # 30 m away, outside pymunk's space until it comes within reach of the robot
    sc = scenario_factory(obstacles=[dict(kind="circle", center=(30.0, 0.0), radius_m=0.3, velocity=(-1.0, 0.0)),
                                     dict(kind="box", center=(-30.0, 3.0), size=(0.5, 0.5), velocity=(1.0, 0.0))],
                          bounds=(-40.0, -5.0, 40.0, 5.0), goal=(4.0, 0.0))
    sim = Sim(sc)
    sim.advance(31.0)
    assert [c.other for c in sim.collisions] == [0]
    assert math.isclose(sim.collisions[0].t, 29.5, abs_tol=0.05)  # 30 m less the two radii, at 1 m/s
