"""`wolfnav goal`: the goal service compose.yaml runs in place of the launcher's own publication."""
import threading

import pytest

from wolfnav.schemas import messages as m
from tests.procs import spawn, stop, wolfnav_cmd

pytestmark = pytest.mark.process


def test_goal_service_latches_the_scenarios_goal_for_a_late_joiner(router, bus):
    proc = spawn(["goal", "paper-s1"], router)
    watcher = bus("planner")
    assert not watcher.wait_for(["goal"], timeout_s=20)
    got, ev = [], threading.Event()
    watcher.subscribe("goal_pose", lambda e: (got.append(e.msg), ev.set()))  # joins after the put
    assert ev.wait(10), "no goal_pose for a late joiner"
    assert m.pose_xyyaw(got[0].pose)[:2] == pytest.approx((10.0, 10.0))
    assert stop(proc) == 0


@pytest.mark.parametrize("args, field", [(["--x", "1"], "--y"), (["--x", "nan", "--y", "1"], "--x"),
                                         (["paper-s1", "--x", "1"], "--x")])
def test_goal_bad_options_exit_2_naming_the_option(args, field):
    import subprocess
    r = subprocess.run(wolfnav_cmd("goal", *args), capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and field in r.stderr and len(r.stderr.strip().splitlines()) == 1
