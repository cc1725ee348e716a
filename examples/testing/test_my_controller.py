"""Integration test of my_controller.py: the default graph (recorder, map server, planner, sim) on
the packaged scenario paper-s1 with it in the controller's place, lockstep, judged from the recording."""
import sys
from pathlib import Path

from wolfnav.testing import assert_no_contact, assert_reached

HERE = Path(__file__).parent


def test_my_controller_reaches_the_goal(wolfnav_launch):
    run = wolfnav_launch("paper-s1", rate=0, subscribe=["cmd_vel"],
                         nodes={"controller": [sys.executable, str(HERE / "my_controller.py")]})
    cmd = run.bus.wait_for("cmd_vel", lambda c: c.twist.linear.x > 0.1, timeout_s=60)  # it drives
    assert abs(cmd.twist.angular.z) <= 0.5
    summary = run.wait_done()
    assert run.stop() == {}  # the recorder finished its file ({path: why} if not)
    assert summary["reached"], summary["reason"]
    assert_reached(run, within_s=40)  # about 31 s: 14.6 m along the plan at up to 0.5 m/s
    assert_no_contact(run)
