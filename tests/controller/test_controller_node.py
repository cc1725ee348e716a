"""The controller process on loopback zenoh, with the test acting as the sim: one cmd_vel per scan,
stamped with it; garbage on scan does not stop the answers; clean exit on SIGINT."""
from __future__ import annotations

import os
import signal
import time

import pytest

from wolfnav.schemas import messages as m
from wolfnav.sim2d.world import Sim
from tests.procs import spawn, stop
from test_controller_handler import GOAL, SCENARIO, odom_msg, scan_msg

pytestmark = pytest.mark.process


def answer(node, stamp, timeout_s=5.0) -> dict:
    """The cmd_vel and controller/status stamped `stamp`, or fail after timeout_s."""
    want = (stamp.sec, stamp.nanosec)
    got: dict = {}
    deadline = time.monotonic() + timeout_s
    while len(got) < 2 and (left := deadline - time.monotonic()) > 0:
        ev = node.next_event(timeout_s=left)
        if ev is None:
            continue
        s = ev.msg.header.stamp
        assert (s.sec, s.nanosec) <= want, f"{ev.key} answers a scan that was never sent"
        if (s.sec, s.nanosec) == want:
            got[ev.key] = ev.msg
    if len(got) < 2:
        pytest.fail(f"no cmd_vel and status for the scan at {want} within {timeout_s} s (got {sorted(got)})")
    return got


def fake_sim(bus, keys=("cmd_vel", "controller/status")):
    """The test's node in the sim's place, subscribed to keys, once the controller is up:
    (node, odom publisher, scan publisher).

    A zenoh client, not a peer: two peers that meet at the router open a direct link some time
    after they start, and a sample sent just after the switch can overtake one still on its way
    through the router (seen under load: scan(0) before odom(0), answered stale_input). A client
    sends everything through the router, in the order it was published."""
    node = bus("test", strict=False, mode="client")
    for key in keys:
        node.subscribe(key)
    assert not node.wait_for(["controller"], timeout_s=15), "controller did not come up"
    odom, scan = node.publisher("odom"), node.publisher("scan")
    assert odom.wait_matched(10) and scan.wait_matched(10)
    return node, odom, scan


def test_controller_process_answers_every_scan_with_its_stamp(router, bus):
    proc = spawn(["controller", "--scenario", "paper-s1"], router)
    try:
        sim_node, odom, scan = fake_sim(bus)
        garbage = sim_node.raw_publisher("scan")
        sim_node.publisher("plan").put(m.path(0.0, [SCENARIO.robot.start, (4.5, 4.5), GOAL]))
        sim_node.publisher("goal_pose").put(m.pose_stamped(0.0, *GOAL))

        sim = Sim(SCENARIO)
        statuses = []
        for k in range(30):
            t = sim.t
            odom.put(odom_msg(t, sim.pose, sim.velocity))
            msg = scan_msg(sim, t)
            scan.put(msg)
            got = answer(sim_node, msg.header.stamp)
            cmd, st = got["cmd_vel"], got["controller/status"]
            assert (cmd.twist.linear.x, cmd.twist.angular.z) == (st.v, st.w)
            statuses.append(st.status)
            if k == 10:
                garbage.put(b"\x00\x01\x00\x00 not a LaserScan at all")
                garbage.put(os.urandom(64))
            sim.set_command(cmd.twist.linear.x, cmd.twist.angular.z)
            sim.advance(0.1)
        # plan and goal reach it within a few scans; from then on it drives
        assert statuses[-10:] == ["ok"] * 10, statuses
        assert sim.velocity[0] > 0.1 and not sim.collisions
    finally:
        rc = stop(proc)
    err = proc.stderr.read().decode()
    assert rc == 0, err
    assert "dropped a bad payload on 'scan'" in err  # the garbage did arrive, and was dropped


@pytest.mark.parametrize("argv, word", [(["--scenario", "no-such-world"], "no-such-world"),
                                        (["--robot-radius", "-1"], "--robot-radius"),
                                        (["--scenario", "paper-s1", "--goal-tolerance", "0.3"], "not both")])
def test_controller_bad_input_is_exit_2_with_one_line(argv, word):
    proc = spawn(["controller", *argv])
    _, err = proc.communicate(timeout=30)
    lines = err.decode().strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and word in lines[0], lines



def next_on(node, key, want, timeout_s):
    """The next message on `key` stamped `want` (sec, nanosec) within timeout_s, else None."""
    deadline = time.monotonic() + timeout_s
    while (left := deadline - time.monotonic()) > 0:
        ev = node.next_event(timeout_s=left)
        if ev is not None and ev.key == key and (ev.msg.header.stamp.sec, ev.msg.header.stamp.nanosec) == want:
            return ev.msg
    return None


def test_lockstep_controller_holds_cmd_vel_until_the_planner_answers_or_the_wait_ends(router, bus):
    from wolfnav.controller.node import REPLAN_WAIT_S
    from test_controller_handler import FAR_PLAN, planner_status, start_pose
    proc = spawn(["controller", "--scenario", "paper-s1", "--lockstep"], router)
    try:
        test = bus("test", strict=False)
        test.subscribe("cmd_vel")
        test.subscribe("controller/status")
        assert not test.wait_for(["controller"], timeout_s=15), "controller did not come up"
        odom, scan, planner = test.publisher("odom"), test.publisher("scan"), test.publisher("planner/status")
        assert odom.wait_matched(10) and scan.wait_matched(10) and planner.wait_matched(10)
        test.publisher("plan").put(m.path(0.0, FAR_PLAN))  # 6 m off the robot: each step asks for a replan
        test.publisher("goal_pose").put(m.pose_stamped(0.0, *GOAL))
        sim = Sim(SCENARIO)

        def tick(t):
            odom.put(odom_msg(t, start_pose()))
            msg = scan_msg(sim, t)
            scan.put(msg)
            return msg.header.stamp.sec, msg.header.stamp.nanosec

        for k in range(50):  # until plan and goal are in and a step asks (before: no_plan, cmd_vel at once)
            want = tick(0.1 * k)
            st = next_on(test, "controller/status", want, 5.0)
            assert st is not None, f"no status for the scan at {want}"
            if st.replan_requested:
                break
            assert next_on(test, "cmd_vel", want, 5.0) is not None
        assert st.replan_requested, "the controller never asked for a replan"
        assert next_on(test, "cmd_vel", want, 0.3) is None  # held: the planner has not answered
        planner.put(planner_status(m.to_sec(m.Time(sec=want[0], nanosec=want[1])), "declined"))
        assert next_on(test, "cmd_vel", want, 2.0) is not None  # the answer releases it

        want = tick(20.0)  # no answer at all: cmd_vel still comes, after the bounded wait
        assert next_on(test, "controller/status", want, 5.0).replan_requested
        t0 = time.monotonic()
        assert next_on(test, "cmd_vel", want, REPLAN_WAIT_S + 3.0) is not None
        assert time.monotonic() - t0 >= REPLAN_WAIT_S - 0.3
    finally:
        rc = stop(proc)
    assert rc == 0, proc.stderr.read().decode()


def test_predict_motion_flags_reach_the_config():
    import argparse
    from wolfnav.controller import node as cnode
    p = argparse.ArgumentParser()
    cnode.add_arguments(p)
    assert cnode.make_config(p.parse_args([])).predict_motion is None  # the controller's own default
    assert cnode.make_config(p.parse_args(["--no-predict-motion"])).predict_motion is False
    assert cnode.make_config(p.parse_args(["--predict-motion"])).predict_motion is True


def test_turn_back_flag_reaches_the_config_and_run_passes_it_on():
    import argparse
    from wolfnav.controller import node as cnode
    from wolfnav.controller.variants import variant_flags
    p = argparse.ArgumentParser()
    cnode.add_arguments(p)
    assert cnode.make_config(p.parse_args([])).turn_back_hypothesis is True
    off = p.parse_args(["--no-turn-back"])
    assert cnode.make_config(off).turn_back_hypothesis is False
    assert variant_flags(off) == ["--no-turn-back"] and variant_flags(p.parse_args([])) == []


def test_a_plan_with_a_waypoint_1e9_m_away_is_dropped_and_the_controller_answers_on(router, bus):
    """Issue 18 item 2: resampling that path at 5 cm wanted 211 GiB (MemoryError, the controller
    died); at 1e6 m it stalled 25 s. It is an input error now, dropped before any handler."""
    proc = spawn(["controller", "--scenario", "paper-s1"], router)
    try:
        test, odom, scan = fake_sim(bus)
        plan = test.publisher("plan")
        test.publisher("goal_pose").put(m.pose_stamped(0.0, *GOAL))
        plan.put(m.path(0.0, [SCENARIO.robot.start, (1e9, 4.5), GOAL]))
        plan.put(m.path(0.0, [SCENARIO.robot.start, (1e6, 4.5), GOAL]))
        sim = Sim(SCENARIO)
        for k in range(10):
            t = 0.1 * k
            odom.put(odom_msg(t, sim.pose, sim.velocity))
            msg = scan_msg(sim, t)
            scan.put(msg)
            got = answer(test, msg.header.stamp)
            assert got["controller/status"].status in ("no_plan", "no_goal"), got["controller/status"]
        plan.put(m.path(0.0, [SCENARIO.robot.start, (4.5, 4.5), GOAL]))
        statuses = []
        for k in range(10, 30):
            t = 0.1 * k
            odom.put(odom_msg(t, sim.pose, sim.velocity))
            msg = scan_msg(sim, t)
            scan.put(msg)
            statuses.append(answer(test, msg.header.stamp)["controller/status"].status)
        assert statuses[-5:] == ["ok"] * 5, statuses
    finally:
        rc = stop(proc)
    err = proc.stderr.read().decode()
    assert rc == 0, err
    assert "dropped a bad payload on 'plan'" in err and "world limit" in err


def test_after_a_sigstop_the_controller_answers_the_newest_scan_not_the_queued_ones(router, bus):
    """Issue 18 item 7: stopped for 2 s while scans kept coming, it then sent 23 cmd_vel within
    0.3 s, one per queued scan, and the sim applied each at once. It answers the newest only."""
    import threading

    proc = spawn(["controller", "--scenario", "paper-s1"], router)
    sender_stop = threading.Event()
    sent: list[int] = []  # stamps (ns) of the scans published
    try:
        test, odom, scan = fake_sim(bus, keys=("cmd_vel",))
        test.publisher("plan").put(m.path(0.0, [SCENARIO.robot.start, (4.5, 4.5), GOAL]))
        test.publisher("goal_pose").put(m.pose_stamped(0.0, *GOAL))
        sim = Sim(SCENARIO)
        scan0 = scan_msg(sim, 0.0)

        def sensor() -> None:  # a sim at 10 Hz that goes on whatever the controller does
            k = 0
            while not sender_stop.is_set():
                t = 0.1 * k
                odom.put(odom_msg(t, sim.pose, sim.velocity))
                scan0.header = m.header(t, "base_link")
                scan.put(scan0)
                sent.append(m.to_ns(scan0.header.stamp))
                k += 1
                sender_stop.wait(0.1)

        threading.Thread(target=sensor, daemon=True).start()
        for _ in range(5):  # answering
            ev = test.next_event(timeout_s=10.0)
            assert ev is not None, "no cmd_vel before the stop"
        os.killpg(proc.pid, signal.SIGSTOP)
        time.sleep(2.0)  # the fault itself: 2 s stopped, ~20 scans queue up
        test.drain()
        last_before = sent[-1]
        os.killpg(proc.pid, signal.SIGCONT)
        t0 = time.monotonic()
        stale = fresh = 0
        while (left := t0 + 0.3 - time.monotonic()) > 0:
            ev = test.next_event(timeout_s=left)
            if ev is not None:
                if m.to_ns(ev.msg.header.stamp) < last_before:
                    stale += 1
                else:
                    fresh += 1
        while fresh == 0 and time.monotonic() < t0 + 5.0:  # it does come back
            ev = test.next_event(timeout_s=0.5)
            fresh += ev is not None and m.to_ns(ev.msg.header.stamp) >= last_before
        assert fresh >= 1, "no answer to a fresh scan after SIGCONT"
        assert stale <= 2, f"{stale} cmd_vel answering scans from the stop within 0.3 s"
    finally:
        sender_stop.set()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGCONT)
        rc = stop(proc)
    err = proc.stderr.read().decode()
    assert rc == 0, err
    assert "older than the newest one" in err
