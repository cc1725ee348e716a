"""SimHandler without zenoh: what goes out when, with which values; the lockstep handshake."""
from __future__ import annotations

import math

import numpy as np
import pytest

from wolfnav.schemas import messages as m
from wolfnav.sim2d.base import WATCHDOG_S
from wolfnav.sim2d.handler import SimHandler
from wolfnav.world.robot import Lidar, RobotLimits
from wolfnav.sim2d.world import Sim

FAST = RobotLimits(max_accel_mps2=100.0, max_decel_mps2=100.0)  # reaches a command within one step


def cmd(t_s, v, w=0.0):
    return m.twist_stamped(t_s, v, w)


def plan():
    return m.path(0.0, [(0.0, 0.0), (4.0, 0.0)])


def keys(out):
    return [k for k, _ in out]


def stamp(msg):
    return m.to_sec(msg.header.stamp)


def run_steps(h, n):
    out = []
    for _ in range(n):
        out += h.step()
    return out


@pytest.fixture
def open_world(scenario_factory):
    return scenario_factory(start=(0.0, 0.0), goal=(4.0, 0.0), heading=0.0)


def test_start_gives_every_message_at_t0_odom_before_scan(open_world):
    h = SimHandler(Sim(open_world))
    out = h.start()
    assert keys(out) == ["tf_static", "clock", "odom", "tf", "sim/obstacles", "scan", "sim/status"]
    odom = dict(out)["odom"]
    x, y, yaw, v, w = m.odom_state(odom)
    assert (x, y, yaw, v, w) == (0.0, 0.0, 0.0, 0.0, 0.0)
    assert odom.header.frame_id == "odom" and odom.child_frame_id == "base_link"
    assert all(stamp(msg) == 0.0 for k, msg in out if k not in ("clock", "sim/obstacles", "tf", "tf_static"))
    status = out[-1][1]
    assert status.running and not status.goal_reached and status.distance_to_goal_m == 4.0


def test_rates_over_one_second(open_world):
    h = SimHandler(Sim(open_world))
    h.start()
    out = run_steps(h, 100)
    counts = {k: keys(out).count(k) for k in set(keys(out))}
    assert counts == {"clock": 50, "odom": 50, "tf": 50, "scan": 10, "sim/status": 10, "sim/obstacles": 10}
    odom_t = [round(stamp(msg), 9) for k, msg in out if k == "odom"]
    assert odom_t == [round(0.02 * i, 9) for i in range(1, 51)]
    scan_t = [round(stamp(msg), 9) for k, msg in out if k == "scan"]
    assert scan_t == [round(0.1 * i, 9) for i in range(1, 11)]
    clock_t = [m.to_sec(msg.clock) for k, msg in out if k == "clock"]
    assert clock_t == [stamp(msg) for k, msg in out if k == "odom"]
    # each scan comes after the odom of its own stamp
    for i, (k, msg) in enumerate(out):
        if k == "scan":
            prev = [o for kk, o in out[:i] if kk == "odom"][-1]
            assert stamp(prev) == stamp(msg)


def test_odom_follows_the_base_accelerating_then_cruising(open_world):
    h = SimHandler(Sim(open_world))
    h.start()
    h.on_message("cmd_vel", cmd(0.0, 0.5))
    odoms = []
    for k in range(300):
        if k % 10 == 0 and k:
            h.on_message("cmd_vel", cmd(h.t, 0.5))  # a controller answering every scan
        odoms += [msg for key, msg in h.step() if key == "odom"]
    t = np.array([stamp(o) for o in odoms])
    x, y, _, v, _ = np.array([m.odom_state(o) for o in odoms]).T
    ramp = t <= 2.5
    assert v[ramp] == pytest.approx(0.2 * t[ramp], abs=1e-9)  # 0.2 m/s² to 0.5 m/s at 2.5 s
    assert v[~ramp] == pytest.approx(0.5, abs=1e-12)
    # x = a t²/2 on the ramp, plus a·dt·t/2 as each 0.01 s step holds the speed it reached
    assert x[ramp] == pytest.approx(0.1 * t[ramp] ** 2 + 0.001 * t[ramp], abs=1e-9)
    assert x[-1] == pytest.approx(0.6275 + 0.5 * 0.5, abs=1e-9)
    assert np.all(y == 0.0)


def test_values_equal_a_bare_sim_with_the_same_commands(open_world):
    h = SimHandler(Sim(open_world, seed=3))
    ref = Sim(open_world, seed=3)
    h.start()
    for k in range(200):
        if k % 10 == 0:
            h.on_cmd_vel(cmd(h.t, 0.8, 0.3))
            ref.set_command(0.8, 0.3)
        out = h.step()
        ref.step()
    x, y, yaw, v, w = m.odom_state(dict(out)["odom"])
    assert (x, y, v, w) == (ref.pose[0], ref.pose[1], *ref.velocity)
    assert yaw == pytest.approx(math.remainder(ref.pose[2], 2 * math.pi), abs=1e-12)


def test_watchdog_brakes_when_commands_stop(open_world):
    h = SimHandler(Sim(open_world))
    h.start()
    for k in range(300):  # 3 s at 0.5 m/s, then silence
        if k % 10 == 0:
            h.on_cmd_vel(cmd(h.t, 0.5))
        h.step()
    last = 2.9
    statuses = []
    for _ in range(300):
        statuses += [(h.t, msg, h.sim.velocity[0]) for key, msg in h.step() if key == "sim/status"]
    active = [t for t, s, _ in statuses if s.watchdog_active]
    assert min(active) == pytest.approx(last + WATCHDOG_S, abs=1e-9)
    stopped = [t for t, _, v in statuses if v == 0.0]
    assert min(stopped) == pytest.approx(last + WATCHDOG_S + 0.5 / 0.4, abs=0.1)  # braking at 0.4 m/s²


def test_scan_message_follows_rep117_and_the_lidar_geometry(scenario_factory):
    lidar = Lidar(beams=8, range_min_m=0.5, range_max_m=2.0)
    sc = scenario_factory(obstacles=[dict(kind="circle", center=(0.6, 0.0), radius_m=0.3)],
                          start=(0.0, 0.0), goal=(-4.0, 0.0), heading=0.0, lidar=lidar)
    h = SimHandler(Sim(sc))
    scan = dict(h.start())["scan"]
    assert scan.header.frame_id == "base_link" and stamp(scan) == 0.0
    assert scan.ranges.dtype == np.float32 and len(scan.ranges) == 8
    assert scan.angle_min == pytest.approx(-math.pi) and scan.angle_increment == pytest.approx(math.pi / 4)
    assert scan.range_min == pytest.approx(0.5) and scan.range_max == pytest.approx(2.0)
    assert scan.scan_time == pytest.approx(0.1)
    ahead = 4  # angle_min + 4 · 45° = 0: straight at the disc, 0.3 m away, inside range_min
    assert scan.ranges[ahead] == -np.inf
    assert scan.ranges[0] == np.inf  # behind: the wall is 5 m away, beyond range_max


def test_obstacle_markers_ids_types_scale_and_motion(scenario_factory):
    sc = scenario_factory(obstacles=[
        dict(kind="circle", center=(2.0, 2.0), radius_m=0.3),
        dict(kind="box", center=(-2.0, 2.0), size=(0.8, 0.4), angle_rad=0.5),
        dict(kind="circle", center=(2.0, -2.0), radius_m=0.25, velocity=(-0.5, 0.0)),
    ])
    h = SimHandler(Sim(sc))
    h.start()
    out = run_steps(h, 10)
    arr = dict(out)["sim/obstacles"]
    mk = arr.markers
    assert [k.id for k in mk] == [0, 1, 2]
    assert [k.type for k in mk] == [m.Marker.CYLINDER, m.Marker.CUBE, m.Marker.CYLINDER]
    assert (mk[0].scale.x, mk[0].scale.y) == (0.6, 0.6)
    assert (mk[1].scale.x, mk[1].scale.y) == (0.8, 0.4)
    assert m.pose_xyyaw(mk[1].pose)[2] == pytest.approx(0.5)
    assert all(stamp(k) == pytest.approx(0.1) and k.header.frame_id == "odom" for k in mk)
    assert mk[2].pose.position.x == pytest.approx(2.0 - 0.5 * 0.1)  # where it is at t = 0.1


def test_collision_is_logged_once_when_it_happens_and_counted(scenario_factory):
    sc = scenario_factory(obstacles=[dict(kind="circle", center=(1.0, 0.0), radius_m=0.3)],
                          start=(0.0, 0.0), goal=(4.0, 1.0), heading=0.0, limits=FAST)
    h = SimHandler(Sim(sc))
    h.start()
    logs, statuses = [], []
    for k in range(200):
        if k % 10 == 0:
            h.on_cmd_vel(cmd(h.t, 1.0))
        for key, msg in h.step():
            (logs if key == "rosout" else statuses if key == "sim/status" else []).append(msg)
    assert len(logs) == 1
    hit_t = h.sim.collisions[0].t
    assert hit_t == pytest.approx(0.5, abs=0.02)  # the edges meet 0.5 m ahead at 1 m/s
    assert m.to_sec(logs[0].stamp) == pytest.approx(hit_t) and logs[0].level == 30
    assert "obstacle 0" in logs[0].msg
    assert statuses[-1].collisions == 1 and statuses[-1].last_contact == "0"


def test_ignored_commands_count_the_base_and_the_bus(open_world):
    dropped = {"n": 2}
    h = SimHandler(Sim(open_world), dropped_commands=lambda: dropped["n"])
    h.start()
    h.on_cmd_vel(cmd(0.0, math.nan))
    status = dict(run_steps(h, 10))["sim/status"]
    assert status.ignored_commands == 3


def test_goal_pose_replaces_the_scenario_goal(open_world):
    h = SimHandler(Sim(open_world))
    h.on_message("goal_pose", m.pose_stamped(0.0, 0.0, 0.1))
    status = dict(h.start())["sim/status"]
    assert status.distance_to_goal_m == pytest.approx(0.1) and status.goal_reached


# --- lockstep -------------------------------------------------------------------------------

def test_lockstep_time_does_not_start_before_a_plan(scenario_factory):
    sc = scenario_factory(heading=0.0, lidar=Lidar(noise_std_m=0.05))
    h = SimHandler(Sim(sc, seed=1), lockstep=True)
    assert not h.ready
    with pytest.raises(RuntimeError):
        h.start()
    first = h.idle()
    assert keys(first) == ["tf_static", "clock", "odom", "tf", "sim/obstacles", "scan", "sim/status"]
    assert "tf_static" not in keys(h.idle())  # latched: once
    for _ in range(5):
        again = dict(h.idle())
    assert h.t == 0.0 and not again["sim/status"].running and h.awaiting is None
    np.testing.assert_array_equal(again["scan"].ranges, dict(first)["scan"].ranges)  # one noise draw
    h.on_message("plan", m.path(0.0, []))  # an empty path is no plan
    assert not h.ready
    h.on_message("plan", plan())
    tick0 = dict(h.start())
    assert tick0["sim/status"].running and h.awaiting == 0.0
    np.testing.assert_array_equal(tick0["scan"].ranges, dict(first)["scan"].ranges)


def test_lockstep_waits_for_the_matching_stamp(open_world):
    h = SimHandler(Sim(open_world), lockstep=True)
    h.on_plan(plan())
    h.start()
    with pytest.raises(RuntimeError):
        h.step()  # tick 0 is open
    assert h.on_cmd_vel(cmd(0.0, 0.5))
    out = run_steps(h, 10)
    assert h.awaiting == pytest.approx(0.1) and keys(out)[-2:] == ["scan", "sim/status"]
    assert h.sim.steps == 10
    # a late answer to tick 0 is applied at once but does not release tick 0.1
    assert not h.on_cmd_vel(cmd(0.0, 0.3))
    assert h.awaiting == pytest.approx(0.1) and h.sim.base.cmd_v == 0.3
    assert not h.on_cmd_vel(cmd(0.2, 0.4))  # nor does one from the future
    assert h.on_cmd_vel(cmd(0.1, 0.5))
    assert h.awaiting is None and h.sim.base.cmd_v == 0.5 and h.sim.base.last_command_t == pytest.approx(0.1)


def test_lockstep_timeout_counts_a_miss_and_the_watchdog_rules(open_world):
    h = SimHandler(Sim(open_world), lockstep=True)
    h.on_plan(plan())
    h.start()
    h.on_cmd_vel(cmd(0.0, 0.5))
    status = None
    for tick in range(1, 11):  # no answer from 0.1 s on
        out = run_steps(h, 10)
        status = dict(out)["sim/status"]
        assert status.lockstep_misses == tick - 1
        logs = h.lockstep_timeout()
        assert len(logs) == 1 and f"t = {0.1 * tick:.2f} s" in logs[0][1].msg
        assert h.awaiting is None and h.lockstep_misses == tick
        assert status.watchdog_active == (h.t >= WATCHDOG_S - 1e-9)
    assert h.lockstep_timeout() == []  # nothing open: nothing missed
    assert h.sim.base.watchdog_trips == 1


def test_lockstep_is_deterministic(scenario_factory):
    sc = scenario_factory(obstacles=[dict(kind="circle", center=(2.0, 1.0), radius_m=0.4, velocity=(0.0, -0.2))],
                          heading=0.0, lidar=Lidar(noise_std_m=0.02))

    def run():
        h = SimHandler(Sim(sc, seed=7), lockstep=True)
        h.on_plan(plan())
        out = h.start()
        trace = []
        while h.t < 3.0:
            scan = [msg for k, msg in out if k == "scan"][-1]
            v = 0.6 if np.nanmin(np.abs(scan.ranges)) > 0.8 else 0.1
            h.on_cmd_vel(cmd(stamp(scan), v, 0.2))
            out = run_steps(h, 10)
            trace.append((m.odom_state(dict(out)["odom"]), bytes(dict(out)["scan"].ranges)))
        return trace

    assert run() == run()


def test_tf_is_the_odom_pose_and_tf_static_the_lidar_mount(open_world):
    h = SimHandler(Sim(open_world))
    out0 = h.start()
    h.on_cmd_vel(cmd(0.0, 0.5, 0.3))
    out = run_steps(h, 20)
    pairs = [(dict(out[i:i + 3]).get("odom"), msg) for i, (k, msg) in enumerate(out) if k == "tf"]
    assert len(pairs) == 10
    for _, tfm in pairs:
        [tf] = tfm.transforms
        assert (tf.header.frame_id, tf.child_frame_id) == ("odom", "base_link")
    odom = [msg for k, msg in out if k == "odom"][-1]
    [tf] = [msg for k, msg in out if k == "tf"][-1].transforms
    assert tf.header.stamp == odom.header.stamp and m.transform_xyyaw(tf) == pytest.approx(m.odom_state(odom)[:3])
    [mount] = dict(out0)["tf_static"].transforms
    assert (mount.header.frame_id, mount.child_frame_id) == ("base_link", "laser")
    assert m.transform_xyyaw(mount) == (0.0, 0.0, 0.0)  # the sim's lidar sits at the centre, forward
    [mount] = SimHandler(Sim(open_world), lidar_pose=(0.1, 0.0, 0.5)).tf_static_msg().transforms
    assert m.transform_xyyaw(mount) == pytest.approx((0.1, 0.0, 0.5))  # a robot description's lidar_pose


def test_a_plain_twist_drives_the_base_and_closes_the_open_tick(open_world):
    """--cmd-vel-type twist: a Twist has no stamp, so it answers whichever tick is open; one that
    came before time started answered scan(0), so tick 0 opens already answered."""
    h = SimHandler(Sim(open_world), lockstep=True)
    h.on_plan(plan())
    h.on_cmd_vel(m.twist(0.5, 0.0))  # before start: the answer to the idle scan(0)
    h.start()
    assert h.awaiting is None and h.sim.base.cmd_v == 0.5
    run_steps(h, 10)
    assert h.awaiting == pytest.approx(0.1)
    assert h.on_cmd_vel(m.twist(0.3, 0.1))
    assert h.awaiting is None and (h.sim.base.cmd_v, h.sim.base.cmd_w) == (0.3, 0.1)
