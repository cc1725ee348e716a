"""Lockstep never waits on a message that will not come (issue 18 item 3 and the stall bullet):
- a goal_pose the planner cannot serve (on an obstacle: goal_occupied) leaves the controller with a
  plan that ends elsewhere; it must answer every scan (the no_plan zero) so that the sim closes
  every tick and sim time runs on at the lockstep pace: no tick misses;
- a controller that stops answering (SIGSTOP) ends the run as stalled, with the reason, instead of
  crawling on at one tick per lockstep timeout.
"""
import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest

from wolfnav import topics
from wolfnav.schemas import codec
from wolfnav.schemas import messages as m
from wolfnav.schemas.messages import to_sec
from wolfnav.world.scenario import load_scenario
from tests.procs import spawn, stop

pytestmark = pytest.mark.process

SCENARIO = "paper-s1"  # static: a robot told to stand is not hit by a mover


class Watch:
    """Follows sim/status and controller/status on a running launcher's bus."""

    def __init__(self, endpoint: str):
        from wolfnav.bus import BusOptions, Node
        self.node = Node("test-watch", BusOptions(connect=[endpoint]), strict=False)
        self.t, self.misses, self.statuses = 0.0, 0, set()
        self.changed = threading.Event()

        def on_sim(key, payload, _):
            st = codec.decode(topics.type_of("sim/status"), payload)
            self.t, self.misses = to_sec(st.header.stamp), st.lockstep_misses
            self.changed.set()

        def on_ctrl(key, payload, _):
            self.statuses.add(codec.decode(topics.type_of("controller/status"), payload).status)

        self.node.subscribe_raw("sim/status", on_sim, history=False)
        self.node.subscribe_raw("controller/status", on_ctrl, history=False)

    def wait_until(self, t_s: float, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while self.t < t_s and time.monotonic() < deadline:
            self.changed.wait(0.1)
            self.changed.clear()
        return self.t >= t_s

    def close(self):
        self.node.close()


@pytest.fixture
def lockstep_run(tmp_path):
    """Starts `wolfnav run SCENARIO --rate 0`; yields (process, run.json state, Watch)."""
    procs, watches = [], []

    def start(*extra: str):
        services = tmp_path / "run.services"
        proc = spawn(["run", SCENARIO, "--rate", "0", "--json", "--quiet", "--no-record",
                      "--service-logs", str(services), *extra], text=True)
        procs.append(proc)
        state_file, deadline = services / "run.json", time.monotonic() + 120
        while not state_file.exists() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        if not state_file.exists():
            stop(proc)
            pytest.fail(f"the launcher never wrote run.json: {proc.stderr.read()[-2000:]}")
        state = json.loads(state_file.read_text())
        watch = Watch(state["endpoint"])
        watches.append(watch)
        return proc, state, watch

    yield start
    for w in watches:
        w.close()
    for p in procs:
        stop(p)


def summary(proc, timeout_s: float) -> dict:
    out, err = proc.communicate(timeout=timeout_s)
    assert out.strip(), err[-2000:]
    return json.loads(out.strip().splitlines()[-1]) | {"_rc": proc.returncode, "_err": err[-2000:]}


def test_goal_the_planner_cannot_serve_lets_lockstep_time_run_without_misses(lockstep_run):
    proc, state, watch = lockstep_run("--timeout", "12")
    assert watch.wait_until(1.0, 120), f"the run did not start (t = {watch.t})"
    blocked = load_scenario(SCENARIO).obstacles[0].center  # the goal on an obstacle: goal_occupied
    from wolfnav.bus import BusOptions, Node
    with Node("test-goal", BusOptions(connect=[state["endpoint"]]), strict=False) as node:
        node.publisher("goal_pose").put(m.pose_stamped(watch.t, *blocked, 0.0))
        t0, misses0 = watch.t, watch.misses
        # before the fix every tick waited out the sim's 2 s timeout: 3 s of sim took a minute
        ran = watch.wait_until(t0 + 3.0, 90)
    assert ran and watch.misses == misses0, (t0, watch.t, misses0, watch.misses)
    assert "no_plan" in watch.statuses  # the scans were answered with the no_plan zero
    s = summary(proc, 180)
    assert s["_rc"] == 1 and s["reason"].startswith("timeout"), s


def test_controller_stopped_in_lockstep_ends_the_run_as_stalled(lockstep_run):
    proc, state, watch = lockstep_run("--timeout", "600", "--stall-s", "5")  # the rule, not its default
    assert watch.wait_until(1.0, 120), f"the run did not start (t = {watch.t})"
    ctrl = state["pids"]["controller"]
    os.kill(ctrl, signal.SIGSTOP)
    try:
        s = summary(proc, 180)  # without stall detection: 600 s of sim at one tick per 2 s
    finally:
        try:
            os.kill(ctrl, signal.SIGCONT)
        except ProcessLookupError:
            pass
    assert s["_rc"] == 1 and not s["reached"], s
    assert s["reason"].startswith("stalled: lockstep ticks unanswered") and "controller" in s["reason"], s
