"""`wolfnav sim` as a real process on loopback zenoh: real time against a cmd_vel stream, and lockstep."""
from __future__ import annotations

import math
import queue
import time

import numpy as np
import pytest

from wolfnav.schemas import codec
from wolfnav.schemas import messages as m
from wolfnav.world.scenario import load_scenario
from wolfnav.sim2d.base import WATCHDOG_S
from wolfnav.sim2d.world import Sim
from tests.procs import kill, spawn, stop

pytestmark = pytest.mark.process

OPEN = """
name = "open"
[world]
bounds = [-1.0, -3.0, 14.0, 3.0]
[robot]
radius = 0.2
start = [0.0, 0.0, 0.0]
goal = [12.0, 0.0]
"""


@pytest.fixture
def open_scenario(tmp_path):
    path = tmp_path / "open.toml"
    path.write_text(OPEN)
    return str(path)


def stamp(msg) -> float:
    return m.to_sec(msg.header.stamp)


def on_grid(t: float, period: float) -> bool:
    return abs(t / period - round(t / period)) < 1e-6


class Sub:
    """Everything the sim publishes on a few keys, in arrival order (zenoh's thread appends)."""

    def __init__(self, node, *keys):
        self.q: "queue.Queue[tuple[str, object, float]]" = queue.Queue()
        for key in keys:
            node.subscribe(key, lambda ev: self.q.put((ev.key, ev.msg, time.monotonic())))

    def next(self, timeout_s: float = 5.0):
        try:
            return self.q.get(timeout=timeout_s)
        except queue.Empty:
            raise AssertionError(f"nothing from the sim within {timeout_s} s") from None


def test_real_time_follows_cmd_vel_then_brakes_on_the_watchdog(router, bus, open_scenario):
    proc = spawn(["sim", open_scenario, "--rate", "1"], router)
    try:
        node = bus("cmd-test", strict=False)
        sub = Sub(node, "odom", "scan", "sim/status")
        assert not node.wait_for(["sim"], timeout_s=15)
        pub = node.publisher("cmd_vel")
        nan_pub = node.raw_publisher("cmd_vel")
        odoms, statuses = [], []
        first = last = None
        wall0 = sim0 = None
        while True:  # answer every scan with v = 0.5 m/s for 3 s of sim time
            key, msg, wall = sub.next()
            if key == "odom":
                odoms.append(msg)
                continue
            if key == "sim/status":
                statuses.append(msg)
                continue
            t = stamp(msg)
            if first is None:
                first, wall0, sim0 = t, wall, t
            if t > first + 3.0:
                break
            pub.put(m.twist_stamped(t, 0.5, 0.0))
            last = t
            if abs(t - first - 1.0) < 0.05:  # one NaN command: dropped by the bus, counted
                bad = m.twist_stamped(t, math.nan, 0.0)
                nan_pub.put(codec.encode("geometry_msgs/msg/TwistStamped", bad))
        stop_by = last + WATCHDOG_S + 0.5 / 0.4 + 0.3  # watchdog + braking from 0.5 m/s + latency
        while not odoms or stamp(odoms[-1]) < stop_by:
            key, msg, wall = sub.next()
            (odoms if key == "odom" else statuses if key == "sim/status" else []).append(msg)
        rtf = (stamp(odoms[-1]) - sim0) / (wall - wall0)
        assert stop(proc) == 0
    finally:
        kill(proc)

    t = np.array([stamp(o) for o in odoms])
    x, y, yaw, v, w = np.array([m.odom_state(o) for o in odoms]).T
    assert np.all(np.diff(t) > 0) and all(on_grid(ti, 0.02) for ti in t)
    assert odoms[0].header.frame_id == "odom" and odoms[0].child_frame_id == "base_link"
    assert np.all(y == 0.0) and np.all(yaw == 0.0) and np.all(w == 0.0)
    moving = np.flatnonzero(v > 0)
    t_a = t[moving[0]] - v[moving[0]] / 0.2  # when the first command was taken
    ramp = (t >= t_a) & (t <= t_a + 2.5) & (t <= last)
    assert v[ramp] == pytest.approx(0.2 * (t[ramp] - t_a), abs=1e-6)  # 0.2 m/s²
    cruise = (t > t_a + 2.5) & (t <= last)
    assert cruise.sum() >= 10 and np.all(v[cruise] == 0.5)
    # after the stream: the watchdog (WATCHDOG_S) then braking at 0.4 m/s² to a stop
    after = t > last
    braking = after & (v < 0.5) & (v > 0)
    t_b = t[braking]
    assert last + WATCHDOG_S - 0.02 <= t_b[0] <= last + WATCHDOG_S + 0.3
    assert np.diff(v[braking]) == pytest.approx(-0.4 * 0.02, abs=1e-9)
    assert v[-1] == 0.0 and x[-1] == pytest.approx(x[np.flatnonzero(v == 0)[-1]])
    assert np.all(np.diff(x) >= 0)
    assert statuses[-1].ignored_commands == 1 and statuses[-1].running
    assert statuses[-1].watchdog_active and statuses[-1].lockstep_misses == 0
    assert rtf == pytest.approx(1.0, abs=0.1)


def test_lockstep_advances_exactly_one_tick_per_answer(router, bus, open_scenario):
    n_ticks = 50
    proc = spawn(["sim", open_scenario, "--rate", "0", "--lockstep-timeout", "0.5"], router)
    try:
        node = bus("cmd-test", strict=False)
        sub = Sub(node, "odom", "scan", "sim/status", "clock")
        assert not node.wait_for(["sim"], timeout_s=15)
        pub = node.publisher("cmd_vel")
        # before a plan: t = 0 again and again, running = false
        idle = []
        while len(idle) < 3:
            key, msg, _ = sub.next()
            if key == "sim/status":
                idle.append(msg)
        assert all(stamp(s) == 0.0 and not s.running for s in idle)
        node.publisher("plan").put(m.path(0.0, [(0.0, 0.0), (12.0, 0.0)]))
        odoms, scans, statuses, clocks = [], [], [], []
        answered: set[int] = set()
        wall0 = time.monotonic()
        while True:
            key, msg, wall = sub.next()
            if key == "clock":
                clocks.append(m.to_sec(msg.clock))
            else:
                {"odom": odoms, "scan": scans, "sim/status": statuses}[key].append(msg)
            if key == "scan":
                tick = round(stamp(msg) / 0.1)
                if tick < n_ticks:
                    pub.put(m.twist_stamped(stamp(msg), 0.5, 0.0))
                    answered.add(tick)
                elif tick == n_ticks:
                    wall_all = wall - wall0
                    wall_unanswered = wall
            if key == "sim/status" and msg.lockstep_misses:
                waited = wall - wall_unanswered
            # done when every key has reached the tick after the timeout (keys may arrive in any order)
            if min((max(c, default=0.0) for c in (clocks, map(stamp, odoms), map(stamp, scans),
                                                  map(stamp, statuses))), default=0.0) > 0.1 * (n_ticks + 1) - 1e-6:
                break
        assert stop(proc) == 0
    finally:
        kill(proc)

    running = sorted((s for s in statuses if s.running), key=stamp)
    assert [round(stamp(s), 6) for s in running] == [round(0.1 * k, 6) for k in range(n_ticks + 2)]
    assert [s.lockstep_misses for s in running] == [0] * (n_ticks + 1) + [1]
    assert waited >= 0.45  # the unanswered tick waited for the lockstep timeout
    t_scans = sorted({round(stamp(s), 6) for s in scans})
    assert t_scans == [round(0.1 * k, 6) for k in range(n_ticks + 2)]
    # odom: every 0.02 s once running, each scan's odom first, values those of the pure core
    run_odoms = [o for o in odoms if stamp(o) > 0]
    t = [stamp(o) for o in run_odoms]
    assert t == pytest.approx([0.02 * k for k in range(1, 5 * (n_ticks + 1) + 1)], abs=1e-9)
    assert [c for c in clocks if c > 0] == pytest.approx(t, abs=1e-9)
    ref = Sim(load_scenario(open_scenario))
    for _ in range(n_ticks):
        ref.set_command(0.5, 0.0)
        ref.advance(0.1)
    at_n = next(o for o in run_odoms if abs(stamp(o) - 0.1 * n_ticks) < 1e-9)
    x, y, yaw, v, w = m.odom_state(at_n)
    assert (x, y, v) == (ref.pose[0], ref.pose[1], ref.velocity[0])
    print(f"lockstep: {n_ticks} ticks ({0.1 * n_ticks:.1f} s sim) in {wall_all:.2f} s wall, "
          f"real-time factor {0.1 * n_ticks / wall_all:.1f}")


def test_bad_scenario_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(OPEN.replace("radius = 0.2", "radius = -1.0"))
    proc = spawn(["sim", str(bad)])
    _, err = proc.communicate(timeout=30)
    lines = err.decode().strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1
    assert "robot.radius" in lines[0] and "bad.toml" in lines[0]
