"""The planner service: values of its handler (messages in, messages out), then the process on
loopback zenoh (plan, status, late joiner, clean exit)."""
from __future__ import annotations

import time

import numpy as np
import pytest

from wolfnav.schemas import messages as m
from wolfnav.mapserver.raster import rasterize
from wolfnav.planner.core import get_planner
from wolfnav.planner.core import check_endpoints
from wolfnav.planner.handler import NUDGE_M, PlannerHandler, nudge_start, plan_seed
from wolfnav.replan import STRAY_M
from wolfnav.world.geometry import distance_to_polyline
from wolfnav.world.scenario import load_scenario
from tests.procs import spawn, stop

SCENARIO = load_scenario("paper-s1")
GRID = rasterize(SCENARIO)
START, GOAL = SCENARIO.robot.start, SCENARIO.robot.goal
INSIDE_BOX = (2.5, 2.0)  # the centre of paper-s1's first obstacle


def map_msg():
    return m.occupancy_grid(0.0, GRID.data, GRID.resolution_m, GRID.origin)


def goal_msg(xy=GOAL, t=0.0):
    return m.pose_stamped(t, *xy)


def odom_msg(t, xy, yaw=0.0):
    return m.odometry(t, xy[0], xy[1], yaw, 0.0, 0.0)


def handler(seed=0, planner="gsgwo", **kw) -> PlannerHandler:
    return PlannerHandler(get_planner(planner, robot_radius_m=SCENARIO.robot.radius_m), seed=seed, **kw)


def by_key(out) -> dict:
    return {k: v for k, v in out}


def assert_clear(xy: np.ndarray, clearance_m: float) -> None:
    """Every point of the polyline (sampled every 2 cm) is at least clearance_m from an occupied cell."""
    occ = np.argwhere(GRID.occupied())
    cells = np.column_stack((GRID.origin[0] + (occ[:, 1] + 0.5) * GRID.resolution_m,
                             GRID.origin[1] + (occ[:, 0] + 0.5) * GRID.resolution_m))
    for a, b in zip(xy[:-1], xy[1:]):
        n = max(2, int(np.hypot(*(b - a)) / 0.02))
        pts = a + np.linspace(0, 1, n)[:, None] * (b - a)
        d = np.min(np.hypot(pts[:, None, 0] - cells[None, :, 0], pts[:, None, 1] - cells[None, :, 1]), axis=1)
        assert d.min() >= clearance_m, (a, b, d.min())


def test_no_map_gives_status_no_map_and_no_plan():
    h = handler()
    assert h.handle("odom", odom_msg(0.5, START)) == []
    out = by_key(h.handle("goal_pose", goal_msg()))
    assert list(out) == ["planner/status"]
    assert out["planner/status"].status == "no_map" and not out["planner/status"].feasible


def test_odoms_before_the_map_do_not_repeat_no_map_and_the_map_then_plans():
    """planner/status said no_map once; odoms while the map is missing add nothing (they came
    at 10 Hz, each with another no_map on a latched key), and the map then plans at once."""
    h = handler()
    assert not h.waiting_for_map  # no goal yet: nothing to ask the map's publishers for
    assert by_key(h.handle("goal_pose", goal_msg()))["planner/status"].status == "no_map"
    assert all(h.handle("odom", odom_msg(0.1 * k, START)) == [] for k in range(5))
    assert h.waiting_for_map  # the node's loop asks for the map again (node.Refetch)
    assert "plan" in by_key(h.handle("map", map_msg()))
    assert not h.waiting_for_map


def test_map_goal_pose_give_a_feasible_plan_from_the_pose_stamped_with_it():
    h = handler()
    h.handle("map", map_msg())
    h.handle("goal_pose", goal_msg())
    odom = odom_msg(0.0, START)
    odom.header.stamp = m.Time(sec=3, nanosec=123_456_789)
    out = by_key(h.handle("odom", odom))  # the first pose completes the inputs
    plan, status = out["plan"], out["planner/status"]
    xy = m.path_xy(plan)
    assert np.allclose(xy[0], START) and np.allclose(xy[-1], GOAL) and len(xy) >= 2
    assert (plan.header.stamp.sec, plan.header.stamp.nanosec) == (3, 123_456_789)
    assert plan.header.frame_id == "odom"
    assert status.status == "ok" and status.feasible and status.plan_id == 1
    assert status.length_m == pytest.approx(np.sum(np.hypot(*np.diff(xy, axis=0).T)))
    assert np.hypot(*np.subtract(GOAL, START)) <= status.length_m < 1.3 * np.hypot(*np.subtract(GOAL, START))
    assert_clear(xy, SCENARIO.robot.radius_m)
    assert out["rosout"].level == 20 and "plan 1" in out["rosout"].msg


def test_goal_pose_no_pose_waits_for_odom():
    h = handler()
    h.handle("map", map_msg())
    out = by_key(h.handle("goal_pose", goal_msg()))
    assert list(out) == ["planner/status"] and out["planner/status"].status == "no_pose"
    assert "plan" in by_key(h.handle("odom", odom_msg(0.0, START)))


def test_goal_in_an_obstacle_gives_goal_occupied_and_keeps_the_old_plan():
    h = handler()
    h.handle("map", map_msg())
    h.handle("odom", odom_msg(0.0, START))
    first = by_key(h.handle("goal_pose", goal_msg()))["plan"]
    out = by_key(h.handle("goal_pose", goal_msg(INSIDE_BOX, t=1.0)))
    assert "plan" not in out
    assert out["planner/status"].status == "goal_occupied" and not out["planner/status"].feasible
    assert out["planner/status"].plan_id == 1  # still the first plan
    assert out["rosout"].level == 30 and "goal_occupied" in out["rosout"].msg
    assert np.array_equal(h.plan_xy, m.path_xy(first))


def test_the_same_goal_twice_plans_once():
    h = handler()
    h.handle("map", map_msg())
    h.handle("odom", odom_msg(0.0, START))
    assert "plan" in by_key(h.handle("goal_pose", goal_msg()))
    assert h.handle("goal_pose", goal_msg()) == []  # a late-joiner copy of the same message


def status_msg(t, replan=True):
    st = m.msg_class("wolfnav_msgs/msg/ControllerStatus")
    return st(header=m.header(t, "base_link"), controller="idwa", status="recovering", reason="test", v=0.0, w=0.0,
              local_goal_index=1, replan_requested=replan, candidates=0, admissible=0, xi=0.0, min_obs_m=0.0,
              critic_names=[], critic_scores=np.zeros(0))


def planned(seed=0, planner="gsgwo", **kw) -> PlannerHandler:
    h = handler(seed, planner, **kw)
    h.handle("map", map_msg())
    h.handle("odom", odom_msg(0.0, START))
    h.handle("goal_pose", goal_msg())
    return h


def test_replan_request_plans_from_the_new_pose_at_most_once_per_two_seconds():
    h = planned()
    moved = (1.0, 0.2)  # near the first plan: no stray replan
    assert h.handle("odom", odom_msg(2.5, moved)) == []
    out = by_key(h.handle("controller/status", status_msg(2.5)))
    xy = m.path_xy(out["plan"])
    assert np.allclose(xy[0], moved) and np.allclose(xy[-1], GOAL)
    assert m.to_sec(out["plan"].header.stamp) == pytest.approx(2.5) and out["planner/status"].plan_id == 2
    h.handle("odom", odom_msg(4.0, moved))
    declined = h.handle("controller/status", status_msg(4.0))  # 1.5 s after the last: too soon
    assert [k for k, _ in declined] == ["planner/status"] and declined[0][1].status == "declined"
    assert "rate limited" in declined[0][1].reason and m.to_sec(declined[0][1].header.stamp) == pytest.approx(4.0)
    assert h.handle("controller/status", status_msg(4.0, replan=False)) == []
    h.handle("odom", odom_msg(4.6, moved))
    assert "plan" in by_key(h.handle("controller/status", status_msg(4.6)))


def test_straying_from_the_plan_replans_from_where_the_robot_is():
    h = planned()
    plan = h.plan_xy.copy()
    near = tuple(plan[len(plan) // 2] + [0.3, -0.3])  # beside the plan, on whichever side it passes
    assert distance_to_polyline(near, plan) < STRAY_M
    away = (9.0, 1.0)  # far from any path start -> goal on paper-s1
    assert distance_to_polyline(away, plan) > STRAY_M
    assert h.handle("odom", odom_msg(3.0, near)) == []
    out = by_key(h.handle("odom", odom_msg(3.02, away)))
    assert np.allclose(m.path_xy(out["plan"])[0], away) and "off the plan" in out["rosout"].msg
    assert distance_to_polyline(away, h.plan_xy) == pytest.approx(0.0)


def stamp_of(msg) -> tuple[int, int]:
    return msg.header.stamp.sec, msg.header.stamp.nanosec


def test_every_replan_request_is_answered_with_its_own_stamp():
    h = handler()
    early = h.handle("controller/status", status_msg(0.3))  # nothing to plan with yet
    assert [k for k, _ in early] == ["planner/status"] and early[0][1].status == "declined"
    assert "no goal" in early[0][1].reason and stamp_of(early[0][1]) == (0, 300_000_000)
    h.handle("map", map_msg())
    h.handle("odom", odom_msg(0.0, START))
    h.handle("goal_pose", goal_msg())
    answers = []
    for t in (0.5, 1.0, 2.1, 2.2, 4.2):
        h.handle("odom", odom_msg(t, (1.0, 0.2)))
        out = h.handle("controller/status", status_msg(t))
        st = by_key(out)["planner/status"]
        assert stamp_of(st) == stamp_of(m.odometry(t, 0, 0, 0, 0, 0))
        answers.append(st.status)
        if "plan" in by_key(out):
            assert stamp_of(by_key(out)["plan"]) == stamp_of(st)
    # 0.5 and 1.0: < 2 s after the first plan (t = 0); 2.1 plans; 2.2 too soon; 4.2 plans again
    assert answers == ["declined", "declined", "ok", "declined", "ok"]
    assert h.handle("controller/status", status_msg(4.3, replan=False)) == []  # no request, no answer


def test_a_request_plans_from_the_odom_of_its_stamp_not_a_later_one():
    h = planned()
    at_request, later = (1.0, 0.2), (1.3, 0.5)
    h.handle("odom", odom_msg(2.5, at_request))
    h.handle("odom", odom_msg(2.52, later))  # arrived before the request was handled
    out = by_key(h.handle("controller/status", status_msg(2.5)))
    assert np.allclose(m.path_xy(out["plan"])[0], at_request)
    assert stamp_of(out["plan"]) == stamp_of(out["planner/status"]) == (2, 500_000_000)


def test_a_request_that_overtakes_its_odom_waits_for_it():
    h = planned()
    h.handle("odom", odom_msg(2.48, (0.9, 0.2)))
    assert h.handle("controller/status", status_msg(2.5)) == []  # odom(2.5) is still on the way
    out = by_key(h.handle("odom", odom_msg(2.5, (1.0, 0.2))))
    assert np.allclose(m.path_xy(out["plan"])[0], (1.0, 0.2))
    assert stamp_of(out["planner/status"]) == (2, 500_000_000) and h.requests == []


def test_lockstep_planner_does_not_replan_by_itself_when_the_robot_strays():
    h = planned(lockstep=True)
    away = (9.0, 1.0)
    assert distance_to_polyline(away, h.plan_xy) > STRAY_M
    assert h.handle("odom", odom_msg(3.0, away)) == []  # the lockstep controller asks instead
    out = by_key(h.handle("controller/status", status_msg(3.0)))
    assert np.allclose(m.path_xy(out["plan"])[0], away)


HUGGING = (1.65, 2.0)  # 0.25 m left of paper-s1's first box: outside the robot (0.2), inside r_infl (0.3)


def test_a_start_in_the_soft_zone_is_planned_from_as_it_is():
    """gsgwo-guided's lethal zone ends at the robot radius: 0.25 m off the box needs no nudge."""
    h = planned(planner="gsgwo-guided", lockstep=True)
    h.handle("odom", odom_msg(2.5, HUGGING))
    out = by_key(h.handle("controller/status", status_msg(2.5)))
    st, xy = out["planner/status"], m.path_xy(out["plan"])
    assert st.status == "ok" and "start moved" not in st.reason and np.allclose(xy[0], HUGGING)
    assert_clear(xy, SCENARIO.robot.radius_m - 0.5 * GRID.resolution_m)


def test_a_start_inside_the_inflation_is_nudged_free_and_the_path_begins_at_the_pose():
    h = planned(lockstep=True)  # only the request plans (the pose may be > STRAY_M off the first plan)
    infl = h.planner.config.inflation_m
    assert check_endpoints(GRID, HUGGING, GOAL, infl) == "start_occupied"  # what the core says alone
    h.handle("odom", odom_msg(2.5, HUGGING))
    out = by_key(h.handle("controller/status", status_msg(2.5)))
    st, xy = out["planner/status"], m.path_xy(out["plan"])
    assert st.status == "ok" and st.feasible and "start moved" in st.reason
    assert np.allclose(xy[0], HUGGING) and np.allclose(xy[-1], GOAL)
    free = xy[1]
    assert 0.0 < np.hypot(*(free - HUGGING)) <= NUDGE_M
    assert check_endpoints(GRID, free, GOAL, infl) == ""  # the plan proper starts outside the inflation
    assert free[0] < HUGGING[0] + 1e-9  # away from the box, not past it
    assert_clear(xy[1:], infl - 0.5 * GRID.resolution_m)  # the optimizer's path: clear by r_infl (grid error)
    assert_clear(xy[:2], SCENARIO.robot.radius_m)  # the way out never touches the box
    assert st.length_m == pytest.approx(np.sum(np.hypot(*np.diff(xy, axis=0).T)))
    assert distance_to_polyline(HUGGING, h.plan_xy) == pytest.approx(0.0)


def test_nudge_start_values():
    infl = 0.3
    assert nudge_start(GRID, INSIDE_BOX, GOAL, infl) is None  # 0.6 m deep in the box: nothing within 0.5 m
    a = nudge_start(GRID, HUGGING, GOAL, infl)
    assert a == nudge_start(GRID, HUGGING, GOAL, infl)  # deterministic
    # clearance 0.25 m -> at least r_infl + half a cell = 0.325 m: ~0.08 m out, to the nearest cell center
    assert 0.07 <= np.hypot(*np.subtract(a, HUGGING)) <= 0.08 + GRID.resolution_m
    h = planned()
    h.handle("odom", odom_msg(2.5, INSIDE_BOX))
    st = by_key(h.handle("controller/status", status_msg(2.5)))["planner/status"]
    assert st.status == "start_occupied" and "no free start within" in st.reason


def test_plans_are_deterministic_and_seeded_per_attempt():
    a, b = planned(seed=7), planned(seed=7)
    assert np.array_equal(a.plan_xy, b.plan_xy)
    assert plan_seed(7, 0) != plan_seed(7, 1) != plan_seed(8, 1)
    assert a.last_result.seed == plan_seed(7, 0)


# -- the process -------------------------------------------------------------------------------

def next_on(node, key, timeout_s=10.0):
    """The next event on `key` within the timeout (other keys skipped), or fail."""
    deadline = time.monotonic() + timeout_s
    while (left := deadline - time.monotonic()) > 0:
        ev = node.next_event(timeout_s=left)
        if ev is not None and ev.key == key:
            return ev
    pytest.fail(f"nothing on {key!r} within {timeout_s} s")


@pytest.mark.process
def test_planner_process_plans_serves_late_joiners_and_exits_cleanly(router, bus):
    proc = spawn(["planner", "--scenario", "paper-s1", "--seed", "3"], router)
    try:
        test = bus("test", strict=False)
        test.subscribe("plan")
        test.subscribe("planner/status")
        assert not test.wait_for(["planner"], timeout_s=15), "planner did not come up"
        test.publisher("map").put(map_msg())
        test.publisher("goal_pose").put(goal_msg())
        odom = test.publisher("odom")
        assert odom.wait_matched(10)
        plan = status = None
        for k in range(100):  # odom at 10 Hz, as a sim would, until both answers are in
            odom.put(odom_msg(0.0, START))
            ev = test.next_event(timeout_s=0.1)
            if ev is not None and ev.key == "plan":
                plan = ev.msg
            if ev is not None and ev.key == "planner/status" and ev.msg.status == "ok":
                status = ev.msg
            if plan is not None and status is not None:
                break
        assert plan is not None and status is not None, "no plan within 10 s"
        xy = m.path_xy(plan)
        assert np.allclose(xy[0], START) and np.allclose(xy[-1], GOAL)
        assert status.feasible and status.planner == "gsgwo" and status.plan_id >= 1
        late = bus("late", strict=False)
        late.subscribe("plan")
        assert np.array_equal(m.path_xy(next_on(late, "plan", 5.0).msg), xy)
    finally:
        rc = stop(proc)
    assert rc == 0, proc.stderr.read().decode()


def test_planner_bad_scenario_is_exit_2_with_one_line():
    proc = spawn(["planner", "--scenario", "no-such-world"])
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 2
    lines = err.decode().strip().splitlines()
    assert len(lines) == 1 and "no-such-world" in lines[0]


def test_a_goal_off_the_map_gives_goal_outside_map():
    """Issue 18 item 10: not goal_occupied, which sends a user looking for an obstacle."""
    h = handler()
    h.handle("map", map_msg())
    h.handle("odom", odom_msg(0.0, START))
    st = by_key(h.handle("goal_pose", goal_msg((40.0, 5.0))))["planner/status"]
    assert st.status == "goal_outside_map" and not st.feasible


@pytest.mark.process
def test_maps_whose_size_disagrees_with_their_data_leave_the_planner_planning(router, bus):
    """Issue 18 item 1: each such map raised ValueError in grid_arrays and killed the planner;
    four of them and the launcher gave up. Now the bus drops them and the next good map plans."""
    proc = spawn(["planner", "--scenario", "paper-s1", "--seed", "3"], router)
    try:
        test = bus("test", strict=False)
        test.subscribe("plan")
        assert not test.wait_for(["planner"], timeout_s=15), "planner did not come up"
        maps, odom = test.publisher("map"), test.publisher("odom")
        assert odom.wait_matched(10)
        for extra in (1, 2, 3, 4):
            bad = map_msg()
            bad.info.width += extra
            maps.put(bad)
        test.publisher("goal_pose").put(goal_msg())
        odom.put(odom_msg(0.0, START))
        maps.put(map_msg())
        # odom at 10 Hz, as a sim would, until the plan is in. A deadline, not a count of events:
        # a loaded machine can hold the map back (the planner asks our new publisher for its
        # cache first) while every odom is answered at once (CI once spent 300 polls in 0.2 s)
        plan, deadline = None, time.monotonic() + 30.0
        while plan is None and time.monotonic() < deadline:
            odom.put(odom_msg(0.0, START))
            tick = time.monotonic() + 0.1
            while plan is None and (ev := test.next_event(timeout_s=max(0.0, tick - time.monotonic()))) is not None:
                plan = ev.msg if ev.key == "plan" else None
    finally:
        rc = stop(proc)
    err = proc.stderr.read().decode()
    assert plan is not None, f"no plan from the good map (test node received {dict(test.received)}):\n{err[-3000:]}"
    assert np.allclose(m.path_xy(plan)[-1], GOAL)
    assert rc == 0, err
    assert "dropped a bad payload on 'map'" in err and "but data has" in err


def test_lockstep_drops_the_wall_clock_budget_and_keeps_the_evaluation_budget(caplog):
    # a wall-clock cap makes a plan depend on the machine's load; a lockstep run must not
    import argparse
    import logging

    from wolfnav.planner import node

    def args(*argv):
        p = argparse.ArgumentParser()
        node.add_arguments(p)
        return p.parse_args(["--scenario", "paper-s1", "--budget-ms", "5", "--max-evaluations", "900", *argv])

    with caplog.at_level(logging.INFO, logger="wolfnav.planner"):
        locked = node.make_handler(args("--lockstep")).planner.config
    assert locked.budget_ms == 0.0 and locked.max_evaluations == 900
    assert "lockstep: budget_ms 5 ignored" in caplog.text
    assert node.make_handler(args()).planner.config.budget_ms == 5.0
