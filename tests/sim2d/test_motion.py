"""The unicycle (formula 21) and the moving obstacles' motion (docs/interfaces.md §5)."""
from __future__ import annotations

import math

import pytest

from wolfnav.world.model import Obstacle, RobotLimits
from wolfnav.world.motion import obstacle_position, unicycle_step
from wolfnav.sim2d.world import STEP_S, Sim


def arc(x0, y0, th0, v, w, t):
    """Closed-form pose after t at constant (v, w), w != 0."""
    r = v / w
    return x0 + r * (math.sin(th0 + w * t) - math.sin(th0)), y0 - r * (math.cos(th0 + w * t) - math.cos(th0)), th0 + w * t


@pytest.mark.parametrize("v,w", [(0.8, 0.3), (1.2, -0.5), (0.5, 1e-5), (-0.3, 0.2)])
def test_unicycle_steps_follow_the_closed_form_arc(v, w):
    pose = (1.0, -2.0, 0.7)
    for _ in range(1000):  # 10 s in 0.01 s steps
        pose = unicycle_step(*pose, v, w, 0.01)
    expected = arc(1.0, -2.0, 0.7, v, w, 10.0)
    assert pose == pytest.approx(expected, abs=1e-9)


def test_unicycle_straight_step_is_formula_21_exactly():
    x, y, th = unicycle_step(1.0, 2.0, 0.3, 0.7, 0.0, 0.1)
    assert (x, y, th) == (1.0 + 0.7 * math.cos(0.3) * 0.1, 2.0 + 0.7 * math.sin(0.3) * 0.1, 0.3)


def test_formula_21_euler_steps_converge_to_the_same_arc():
    # Formula 21 as printed (Euler) with ever smaller steps approaches what unicycle_step gives in one.
    exact = unicycle_step(0.0, 0.0, 0.2, 1.0, 0.5, 0.1)
    x, y, th, n = 0.0, 0.0, 0.2, 10000
    for _ in range(n):
        x, y, th = x + math.cos(th) * 1.0 * 0.1 / n, y + math.sin(th) * 1.0 * 0.1 / n, th + 0.5 * 0.1 / n
    assert (x, y, th) == pytest.approx(exact, abs=1e-6)


def test_sim_drives_the_arc_once_the_base_is_at_speed(scenario_factory):
    fast = RobotLimits(max_speed_mps=1.0, max_yaw_rate_rps=1.0)
    sim = Sim(scenario_factory(bounds=(-50, -50, 50, 50), heading=0.0, limits=fast))
    for _ in range(1000):  # 10 s: long enough to reach (0.6, 0.4) at 0.2 m/s², 40°/s²
        sim.set_command(0.6, 0.4)
        sim.step()
    assert sim.velocity == (0.6, 0.4)
    p0 = sim.pose
    for _ in range(500):
        sim.set_command(0.6, 0.4)
        sim.step()
    assert sim.pose == pytest.approx(arc(*p0, 0.6, 0.4, 500 * STEP_S), abs=1e-9)


def box(**kw):
    return Obstacle(index=0, kind="box", size=(0.5, 0.5), **kw)


def test_constant_velocity_obstacle():
    ob = box(center=(8.0, 5.0), velocity=(-0.3, 0.1))
    assert obstacle_position(ob, 0.0) == (8.0, 5.0)
    assert obstacle_position(ob, 1.0) == pytest.approx((7.7, 5.1), abs=1e-12)
    assert obstacle_position(ob, 10.0) == pytest.approx((5.0, 6.0), abs=1e-12)
    assert obstacle_position(ob, 100.0) == pytest.approx((-22.0, 15.0), abs=1e-12)  # through walls, for ever


def test_waypoint_loop_starts_at_the_first_point_and_closes():
    # Square loop of side 2: perimeter 8 m at 0.5 m/s, so 16 s a lap.
    wp = ((0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0))
    ob = Obstacle(index=0, kind="circle", center=wp[0], radius_m=0.3, waypoints=wp, speed_mps=0.5)
    assert obstacle_position(ob, 0.0) == (0.0, 0.0)
    assert obstacle_position(ob, 1.0) == pytest.approx((0.5, 0.0), abs=1e-12)
    assert obstacle_position(ob, 10.0) == pytest.approx((1.0, 2.0), abs=1e-12)  # 5 m: 1 m into the third side
    assert obstacle_position(ob, 14.0) == pytest.approx((0.0, 1.0), abs=1e-12)  # closing side last → first
    assert obstacle_position(ob, 16.0) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert obstacle_position(ob, 17.0) == pytest.approx((0.5, 0.0), abs=1e-12)


def test_two_point_patrol_goes_there_and_back():
    ob = Obstacle(index=0, kind="circle", center=(2.0, 8.0), radius_m=0.3,
                  waypoints=((2.0, 8.0), (8.0, 8.0)), speed_mps=0.4)
    assert obstacle_position(ob, 1.0) == pytest.approx((2.4, 8.0), abs=1e-12)
    assert obstacle_position(ob, 10.0) == pytest.approx((6.0, 8.0), abs=1e-12)
    assert obstacle_position(ob, 20.0) == pytest.approx((6.0, 8.0), abs=1e-12)  # 8 m: 2 m back from (8, 8)


def test_static_obstacle_stays():
    ob = box(center=(1.0, 2.0))
    assert obstacle_position(ob, 10.0) == (1.0, 2.0)


def test_sim_reports_obstacles_where_the_contract_puts_them(scenario_factory):
    sc = scenario_factory(obstacles=[
        dict(kind="box", center=(3.0, 3.0), size=(0.8, 0.4), angle_rad=0.3, velocity=(-0.3, 0.0)),
        dict(kind="circle", center=(-2.0, 2.0), radius_m=0.3, waypoints=((-2.0, 2.0), (2.0, 2.0)), speed_mps=0.4),
        dict(kind="circle", center=(0.0, -3.0), radius_m=0.5),
    ])
    sim = Sim(sc)
    sim.advance(10.0)
    assert sim.t == 10.0
    states = sim.obstacle_states()
    assert [(s.index, s.kind) for s in states] == [(0, "box"), (1, "circle"), (2, "circle")]
    assert (states[0].x, states[0].y, states[0].angle) == pytest.approx((0.0, 3.0, 0.3), abs=1e-12)
    assert states[0].dims == (0.8, 0.4)
    assert (states[1].x, states[1].y) == pytest.approx((2.0, 2.0), abs=1e-12)  # 4 m: at the far end
    assert states[1].dims == (0.3,)
    assert (states[2].x, states[2].y) == (0.0, -3.0)
    # pymunk's bodies are where the analytic motion says wherever they could touch the robot; one
    # that never came within reach of it is not moved (contacts are all pymunk is asked about)
    bodies = [b for _, b in sim.world._moving]
    assert tuple(bodies[0].position) == (3.0, 3.0)
    sim.world.update(sim.t, (0.0, 2.5, 0.0), xy=sim.positions())  # a robot right beside it
    assert tuple(bodies[0].position) == pytest.approx((0.0, 3.0), abs=1e-12)
