"""Values of the controller handler: decoded messages in, messages out, no zenoh.

Scans come from sim2d (paper-s1's world), the plan from the planner core, so the handler sees what
the services would send it.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from wolfnav.schemas import codec
from wolfnav.schemas import messages as m
from wolfnav.controller import ControllerConfig, make_controller
from wolfnav.controller.handler import NOT_COMPUTED, ControllerHandler
from wolfnav.mapserver.raster import rasterize
from wolfnav.planner.core import PlannerConfig, create_plan
from wolfnav.world.scenario import load_scenario
from wolfnav.sim2d.world import Sim

SCENARIO = load_scenario("paper-s1")
GOAL = SCENARIO.robot.goal


def scan_msg(sim: Sim, t: float, pose=None):
    """A LaserScan of sim's world at sim's time, from `pose` (default: the robot's), stamped t."""
    lid = sim.lidar
    ranges = sim.scan() if pose is None else lid.scan(pose, sim.shapes(), sim.scenario.bounds, sim.rng)
    return m.laser_scan(t, ranges, lid.angle_min_rad, lid.angle_increment_rad, lid.range_min_m,
                        lid.range_max_m, lid.scan_period_s)


def odom_msg(t: float, pose, vel=(0.0, 0.0)):
    return m.odometry(t, *pose, *vel)


@pytest.fixture(scope="module")
def plan_xy() -> np.ndarray:
    grid = rasterize(SCENARIO)
    r = create_plan(grid, SCENARIO.robot.start, GOAL, "gsgwo", 0, PlannerConfig(robot_radius_m=0.2))
    assert r.feasible
    return r.path()


def handler(name="idwa", plan=None, goal=GOAL, **cfg) -> ControllerHandler:
    h = ControllerHandler(make_controller(name, ControllerConfig(**cfg)))
    if plan is not None:
        h.handle("plan", m.path(0.0, plan))
    if goal is not None:
        h.handle("goal_pose", m.pose_stamped(0.0, *goal))
    return h


def outputs(out) -> dict:
    assert [k for k, _ in out] == ["cmd_vel", "local_plan", "controller/status"]
    return dict(out)


def start_pose():
    return (*SCENARIO.robot.start, SCENARIO.robot.heading0)


def test_cmd_stamp_is_the_scan_stamp_exactly(plan_xy):
    h = handler(plan=plan_xy)
    sim = Sim(SCENARIO)
    scan = scan_msg(sim, 0.0)
    scan.header.stamp = m.Time(sec=12, nanosec=345_678_901)  # no float makes this round trip by luck
    odom = odom_msg(0.0, start_pose())
    odom.header.stamp = m.Time(sec=12, nanosec=345_678_901)
    h.handle("odom", odom)
    out = outputs(h.handle("scan", scan))
    for key in ("cmd_vel", "local_plan", "controller/status"):
        assert (out[key].header.stamp.sec, out[key].header.stamp.nanosec) == (12, 345_678_901)
    st = out["controller/status"]
    assert st.status == "ok" and st.controller == "idwa"
    assert st.candidates == 420 and 0 < st.admissible <= 420
    assert st.critic_names == ["heading", "clearance", "adaptive_speed", "path_offset"]
    assert len(st.critic_scores) == 4 and np.all(st.critic_scores >= 0)
    assert 0.15 <= st.xi <= 0.6
    assert st.local_goal_index == 1  # the first key node after the start
    assert out["cmd_vel"].twist.linear.x == st.v and out["cmd_vel"].twist.angular.z == st.w
    assert st.v > 0.0  # it sets off
    lp = m.path_xy(out["local_plan"])
    assert len(lp) == 31 and np.allclose(lp[0], SCENARIO.robot.start)
    for msg in out.values():  # everything survives the strict codec (no NaN/inf where the wire forbids it)
        wire = codec.encode(msg.__msgtype__, msg)
        assert codec.encode(msg.__msgtype__, codec.decode(msg.__msgtype__, wire)) == wire


def test_scan_is_paired_with_the_odom_of_its_stamp(plan_xy):
    h = handler(plan=plan_xy)
    sim = Sim(SCENARIO)
    h.handle("odom", odom_msg(1.0, (0.0, 0.0, 0.8)))
    h.handle("odom", odom_msg(1.02, (0.3, 0.1, 0.8)))  # newer, arrived before the scan was handled
    out = outputs(h.handle("scan", scan_msg(sim, 1.0)))
    assert np.allclose(m.path_xy(out["local_plan"])[0], (0.0, 0.0))
    out = outputs(h.handle("scan", scan_msg(sim, 1.01)))  # no odom of this stamp: the latest
    assert np.allclose(m.path_xy(out["local_plan"])[0], (0.3, 0.1))


@pytest.mark.parametrize("odom_t, why", [(None, "no odometry"), (9.4, "off the scan"), (10.6, "off the scan")])
def test_stale_or_missing_odom_gives_zero_and_stale_input(plan_xy, odom_t, why):
    h = handler(plan=plan_xy)
    sim = Sim(SCENARIO)
    if odom_t is not None:
        h.handle("odom", odom_msg(odom_t, start_pose(), (1.0, 0.3)))  # moving: still zero, not braking
    out = outputs(h.handle("scan", scan_msg(sim, 10.0)))
    st = out["controller/status"]
    assert st.status == "stale_input" and why in st.reason
    assert out["cmd_vel"].twist.linear.x == 0.0 and out["cmd_vel"].twist.angular.z == 0.0
    assert m.to_sec(out["cmd_vel"].header.stamp) == pytest.approx(10.0)


def test_odom_just_inside_the_limit_is_used(plan_xy):
    h = handler(plan=plan_xy)
    h.handle("odom", odom_msg(9.6, start_pose()))
    assert outputs(h.handle("scan", scan_msg(Sim(SCENARIO), 10.0)))["controller/status"].status == "ok"


def test_goal_reached_gives_zero():
    h = handler("dwa")
    sim = Sim(SCENARIO)
    near = (GOAL[0] - 0.1, GOAL[1] - 0.1, 0.5)  # 0.14 m from the goal, tolerance 0.25 m
    h.handle("odom", odom_msg(3.0, near, (0.2, 0.1)))
    out = outputs(h.handle("scan", scan_msg(sim, 3.0, near)))
    assert out["controller/status"].status == "goal_reached"
    assert (out["cmd_vel"].twist.linear.x, out["cmd_vel"].twist.angular.z) == (0.0, 0.0)


def test_no_goal_and_no_plan_give_zero_with_their_status(plan_xy):
    sim = Sim(SCENARIO)
    cases = [(handler("idwa", plan=plan_xy, goal=None), "no_goal"),
             (handler("dwa", goal=None), "no_goal"),
             (handler("idwa", plan=None), "no_plan"),
             (handler("idwa", plan=plan_xy, goal=(5.0, 9.0)), "no_plan")]  # plan is for another goal
    for h, status in cases:
        h.handle("odom", odom_msg(0.0, start_pose(), (0.5, 0.0)))
        out = outputs(h.handle("scan", scan_msg(sim, 0.0)))
        assert out["controller/status"].status == status, (h.controller.name, status)
        assert out["cmd_vel"].twist.linear.x == 0.0 and out["cmd_vel"].twist.angular.z == 0.0


def test_dwa_ignores_the_plan(plan_xy):
    sim = Sim(SCENARIO)
    detour = np.array([SCENARIO.robot.start, (8.0, 0.0), (9.0, 9.0), GOAL])
    answers = []
    for plan in (None, plan_xy, detour):
        h = handler("dwa", plan=plan)
        h.handle("odom", odom_msg(0.0, start_pose()))
        out = outputs(h.handle("scan", scan_msg(sim, 0.0)))
        assert out["controller/status"].status == "ok"
        assert out["controller/status"].critic_names == ["heading", "clearance", "speed"]
        assert out["controller/status"].xi == NOT_COMPUTED
        answers.append(codec.encode("geometry_msgs/msg/TwistStamped", out["cmd_vel"]))
    assert answers[0] == answers[1] == answers[2]


def test_invalid_scan_gives_zero(plan_xy):
    h = handler(plan=plan_xy)
    h.handle("odom", odom_msg(0.0, start_pose(), (0.5, 0.0)))
    bad = scan_msg(Sim(SCENARIO), 0.0)
    bad.ranges = np.zeros(0, dtype=np.float32)
    out = outputs(h.handle("scan", bad))
    assert out["controller/status"].status == "stale_input" and "invalid scan" in out["controller/status"].reason
    assert out["cmd_vel"].twist.linear.x == 0.0


# -- replay: the same recorded sequence gives bit-identical commands ----------------------------

def closed_loop(plan_xy, seconds: float):
    """Step sim2d and a handler together (odom at 50 Hz, scan at 10 Hz, each odom(t) before scan(t));
    return the recorded inputs, the cmd_vel bytes answered and the final sim."""
    sim = Sim(SCENARIO, seed=3)
    h = handler("idwa")
    inputs = [("plan", m.path(0.0, plan_xy)), ("goal_pose", m.pose_stamped(0.0, *GOAL))]
    for key, msg in inputs:
        h.handle(key, msg)
    cmds = []
    for k in range(int(round(seconds / 0.02))):
        t = sim.t
        batch = [("odom", odom_msg(t, sim.pose, sim.velocity))]
        if k % 5 == 0:
            batch.append(("scan", scan_msg(sim, t)))
        for key, msg in batch:
            inputs.append((key, msg))
            for out_key, out_msg in h.handle(key, msg):
                if out_key == "cmd_vel":
                    cmds.append(codec.encode("geometry_msgs/msg/TwistStamped", out_msg))
                    sim.set_command(out_msg.twist.linear.x, out_msg.twist.angular.z)
        sim.advance(0.02)
    return inputs, cmds, sim


def replay(inputs) -> list[bytes]:
    h = handler("idwa", plan=None, goal=None)
    return [codec.encode("geometry_msgs/msg/TwistStamped", msg)
            for key, msg in inputs for out_key, msg in h.handle(key, msg) if out_key == "cmd_vel"]


def test_replay_gives_bit_identical_commands_and_progress(plan_xy):
    inputs, live, sim = closed_loop(plan_xy, 8.0)
    assert len(live) == 80  # one answer per scan
    first, second = replay(inputs), replay(inputs)
    assert first == second == live
    start_d = math.hypot(GOAL[0] - SCENARIO.robot.start[0], GOAL[1] - SCENARIO.robot.start[1])
    assert sim.distance_to_goal_m() < start_d - 4.0  # 8 s from rest at 0.2 m/s², ~1.5 m/s top
    assert not sim.collisions
    speeds = [codec.decode("geometry_msgs/msg/TwistStamped", b).twist.linear.x for b in live]
    assert max(speeds) > 1.0


# -- lockstep: the replan handshake -------------------------------------------------------------

PlannerStatus = m.msg_class("wolfnav_msgs/msg/PlannerStatus")
FAR_PLAN = np.array([(6.0, 0.0), (10.0, 4.0), GOAL])  # ends at the goal, 6 m from the start: off the plan


def planner_status(t, status="declined"):
    return PlannerStatus(header=m.header(t, "odom"), planner="gsgwo", status=status, reason="test",
                         feasible=status == "ok", plan_id=2, length_m=0.0, fitness=0.0, time_ms=0.0)


def lockstep_handler(plan=FAR_PLAN, lockstep=True) -> ControllerHandler:
    h = ControllerHandler(make_controller("idwa", ControllerConfig()), lockstep=lockstep)
    h.handle("plan", m.path(0.0, plan))
    h.handle("goal_pose", m.pose_stamped(0.0, *GOAL))
    return h


def ask(h, t=1.0):
    """odom(t) and scan(t) from the start pose; the handler's answer to the scan."""
    h.handle("odom", odom_msg(t, start_pose()))
    return h.handle("scan", scan_msg(Sim(SCENARIO), t))


def stamp(msg):
    return msg.header.stamp.sec, msg.header.stamp.nanosec


def test_lockstep_request_goes_out_first_and_cmd_vel_waits_for_the_answer_with_its_stamp():
    h = lockstep_handler()
    out = ask(h)
    assert [k for k, _ in out] == ["controller/status", "local_plan"]  # status first, no cmd_vel yet
    st = out[0][1]
    assert st.replan_requested and "off the plan" in st.reason and st.status == "ok"
    assert (h.awaiting_replan.sec, h.awaiting_replan.nanosec) == stamp(st) == (1, 0)
    assert h.handle("odom", odom_msg(1.02, start_pose())) == []
    assert h.handle("planner/status", planner_status(0.9)) == []  # answers another request
    released = h.handle("planner/status", planner_status(1.0, "declined"))
    assert [k for k, _ in released] == ["cmd_vel"] and h.awaiting_replan is None
    cmd = released[0][1]
    assert stamp(cmd) == (1, 0) and (cmd.twist.linear.x, cmd.twist.angular.z) == (st.v, st.w)


def test_lockstep_ok_answer_also_waits_for_the_new_plan_and_the_next_scan_follows_it(plan_xy):
    h = lockstep_handler()
    ask(h)
    assert h.handle("planner/status", planner_status(1.0, "ok")) == []  # the plan is not here yet
    new_plan = m.path(1.0, plan_xy)  # stamped with the odom it was planned from: the request's
    released = h.handle("plan", new_plan)
    assert [k for k, _ in released] == ["cmd_vel"] and stamp(released[0][1]) == (1, 0)
    assert np.array_equal(h.plan_xy, plan_xy)
    nxt = outputs(ask(h, 1.1))  # on the new plan: no request, the usual three answers
    assert not nxt["controller/status"].replan_requested and h.awaiting_replan is None


def test_lockstep_plan_before_its_status_releases_on_the_status(plan_xy):
    h = lockstep_handler()
    ask(h)
    assert h.handle("plan", m.path(1.0, plan_xy)) == []  # no answer yet
    assert [k for k, _ in h.handle("planner/status", planner_status(1.0, "ok"))] == ["cmd_vel"]


def test_lockstep_without_an_answer_the_timeout_releases_the_cmd_vel_and_says_so():
    h = lockstep_handler()
    st = dict(ask(h))["controller/status"]
    out = dict(h.replan_timeout())
    assert list(out) == ["cmd_vel", "rosout"]
    assert stamp(out["cmd_vel"]) == (1, 0) and out["cmd_vel"].twist.linear.x == st.v
    assert out["rosout"].level == 30 and "no planner/status" in out["rosout"].msg
    assert h.replan_timeout() == [] and h.awaiting_replan is None
    # a node that did not wait at all: the next scan first lets the held command out
    ask(h, 1.1)
    out = h.handle("scan", scan_msg(Sim(SCENARIO), 1.2))
    assert [k for k, _ in out][:1] == ["cmd_vel"] and stamp(out[0][1]) == (1, 100_000_000)


def test_without_lockstep_nothing_is_held_and_straying_is_the_planners_business():
    h = lockstep_handler(lockstep=False)
    out = outputs(ask(h))
    assert not out["controller/status"].replan_requested and h.awaiting_replan is None


def test_lockstep_scan_without_a_plan_waits_for_it_and_a_repeated_stamp_gets_the_same_answer(plan_xy):
    h = ControllerHandler(make_controller("idwa", ControllerConfig()), lockstep=True)
    h.handle("goal_pose", m.pose_stamped(0.0, *GOAL))
    h.handle("odom", odom_msg(0.0, start_pose()))
    scan = scan_msg(Sim(SCENARIO), 0.0)
    assert h.handle("scan", scan) == [] and h.waiting_plan is scan  # lockstep time starts with the plan
    first = outputs(h.handle("plan", m.path(0.0, plan_xy)))  # the held scan is stepped on the plan
    assert first["controller/status"].status == "ok" and first["cmd_vel"].twist.linear.x > 0.0
    again = outputs(h.handle("scan", scan))  # t = 0 republished, then tick 0: one core step, one answer
    assert codec.encode("geometry_msgs/msg/TwistStamped", again["cmd_vel"]) == \
        codec.encode("geometry_msgs/msg/TwistStamped", first["cmd_vel"])
    # no plan ever: the node gives up and the scan gets the usual no_plan zero
    h2 = ControllerHandler(make_controller("idwa", ControllerConfig()), lockstep=True)
    h2.handle("goal_pose", m.pose_stamped(0.0, *GOAL))
    h2.handle("odom", odom_msg(0.0, start_pose()))
    assert h2.handle("scan", scan) == []
    out = outputs(h2.plan_timeout())
    assert out["controller/status"].status == "no_plan" and out["cmd_vel"].twist.linear.x == 0.0
    assert h2.plan_timeout() == []


def lockstep_driving(plan_xy) -> ControllerHandler:
    """A lockstep handler past its first plan, at the start pose."""
    h = ControllerHandler(make_controller("idwa", ControllerConfig()), lockstep=True)
    h.handle("goal_pose", m.pose_stamped(0.0, *GOAL))
    h.handle("plan", m.path(0.0, plan_xy))
    return h


def scan_at(h, t: float):
    h.handle("odom", odom_msg(t, start_pose()))
    return scan_msg(Sim(SCENARIO), t)


def test_lockstep_goal_the_planner_cannot_serve_holds_one_scan_then_every_scan_is_answered(plan_xy):
    # issue 18 item 3: a goal_pose off the plan's end used to hold every scan for the first-plan wait
    h = lockstep_driving(plan_xy)
    h.handle("goal_pose", m.pose_stamped(0.5, 3.0, 3.0))  # moved: its plan (or failure) is on the way
    held = scan_at(h, 0.6)
    assert h.handle("scan", held) == [] and h.waiting_plan is held and not h.plan_expected_first
    out = dict(h.handle("planner/status", planner_status(0.5, "goal_occupied")))  # none will come
    assert out["controller/status"].status == "no_plan" and out["cmd_vel"].twist.linear.x == 0.0
    assert stamp(out["cmd_vel"]) == (0, 600_000_000) and h.waiting_plan is None
    for t in (0.7, 0.8):  # no plan for this goal: each scan is answered at once with the no_plan zero
        out = outputs(h.handle("scan", scan_at(h, t)))
        assert out["controller/status"].status == "no_plan" and out["cmd_vel"].twist.angular.z == 0.0
    h.handle("goal_pose", m.pose_stamped(0.9, *GOAL))  # back to the plan's goal: driving again
    assert outputs(h.handle("scan", scan_at(h, 1.0)))["controller/status"].status == "ok"


def test_lockstep_after_one_plan_timeout_no_scan_is_held_until_a_new_goal_or_plan(plan_xy):
    h = lockstep_driving(plan_xy)
    h.handle("goal_pose", m.pose_stamped(0.5, 3.0, 3.0))
    assert h.handle("scan", scan_at(h, 0.6)) == []
    assert outputs(h.plan_timeout())["controller/status"].status == "no_plan"  # the node gave up once
    assert outputs(h.handle("scan", scan_at(h, 0.7)))["controller/status"].status == "no_plan"
    h.handle("goal_pose", m.pose_stamped(0.75, 3.5, 3.0))  # another new goal: worth one wait again
    assert h.handle("scan", scan_at(h, 0.8)) == [] and h.waiting_plan is not None


# -- a robot halted inside the safety margin, with the planner's replans ---------------------------

def test_halted_0_046_m_off_a_disc_with_the_planners_replans_it_drives_off_and_reaches_the_goal():
    """paper-s1 with the robot put 0.046 m off the disc at (5, 5), facing it (chaos run 27 halted
    0.046 m off a wall): sim2d, this handler and the planner handler in one loop, each replan the
    planner's answer to the request as a plan message. With recoveries no longer cut short by the
    plan they ask for but moves off the disc still inadmissible within the margin, it turned in place
    round and round and ended stuck at 30.5 s."""
    import dataclasses
    from wolfnav.mapserver.handler import map_messages
    from wolfnav.planner.core import get_planner
    from wolfnav.planner.handler import PlannerHandler
    c, r = np.array([5.0, 5.0]), 1.0 + 0.2 + 0.046
    start = tuple(c - r * np.array([math.cos(math.pi / 4), math.sin(math.pi / 4)]))
    sc = dataclasses.replace(SCENARIO, robot=dataclasses.replace(SCENARIO.robot, start=start,
                                                                 start_heading_rad=math.pi / 4))
    sim = Sim(sc, seed=27)
    ctrl = ControllerHandler(make_controller("idwa", ControllerConfig()))
    planner = PlannerHandler(get_planner("gsgwo", robot_radius_m=0.2), seed=27)
    bus = [("map", map_messages(rasterize(sc))[0][1]), ("goal_pose", m.pose_stamped(0.0, *GOAL))]
    statuses, clearance = [], []
    for k in range(3000):  # 60 s: odom at 50 Hz, scan at 10 Hz, each odom(t) before scan(t)
        if sim.reached_goal():
            break
        bus.append(("odom", odom_msg(sim.t, sim.pose, sim.velocity)))
        if k % 5 == 0:
            bus.append(("scan", scan_msg(sim, sim.t)))
        while bus:
            key, msg = bus.pop(0)
            if key != "plan":
                bus += planner.handle(key, msg)
            for out_key, out_msg in ctrl.handle(key, msg):
                if out_key == "cmd_vel":
                    sim.set_command(out_msg.twist.linear.x, out_msg.twist.angular.z)
                elif out_key == "controller/status":
                    statuses.append(out_msg.status)
                    bus += planner.handle(out_key, out_msg)
        sim.advance(0.02)
        clearance.append(sim.clearance_m())
    assert sim.reached_goal() and not sim.collisions
    assert "stuck" not in statuses
    assert min(clearance) > 0.04
