"""Replay regression: the recorded scans, odoms, goal and plan through the controller's handler give
the recorded cmd_vel again, exactly (wolfnav.testing.assert_replay; the pattern to copy for your own
logs: docs/testing.md)."""
from __future__ import annotations

from wolfnav.controller import make_controller
from wolfnav.controller.handler import ControllerHandler
from wolfnav.logs.reader import read_log
from wolfnav.testing import assert_replay
from wolfnav.world.scenario import load_scenario
from tests.data.make_recording import controller_config
from tests.procs import REPO

INPUTS = ("odom", "scan", "plan", "goal_pose")


def test_recorded_commands_come_out_again_exactly():
    log = read_log(REPO / "tests" / "data" / "paper-s1.mcap")
    scenario = load_scenario(log.meta["scenario"])
    handler = ControllerHandler(make_controller(log.meta["controller"], controller_config(scenario)))
    result = assert_replay(log, handler.handle, inputs=INPUTS, outputs=("cmd_vel",))
    assert result.compared["cmd_vel"] == len(log.of("scan")) > 100
