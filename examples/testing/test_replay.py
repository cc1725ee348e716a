"""Replay regression on a recording: its odom, scan, plan and goal_pose through the controller's
handler, the cmd_vel that come out compared with the recorded ones. data/paper-s1-4s.mcap: the
first 4 s of sim time of a run of packaged paper-s1, made as the project's tests/data recording is
(`python tests/data/make_recording.py --max-s 4 --out ...` in wolfnav's repository)."""
from dataclasses import replace
from pathlib import Path

import pytest

from wolfnav.controller import ControllerConfig, make_controller
from wolfnav.controller.handler import ControllerHandler
from wolfnav.logs.reader import read_log
from wolfnav.testing import assert_replay
from wolfnav.world.scenario import load_scenario

LOG = read_log(Path(__file__).parent / "data" / "paper-s1-4s.mcap")
INPUTS = ("odom", "scan", "plan", "goal_pose")


def handler(**changes) -> ControllerHandler:
    """The controller as the recorded run configured it: the scenario's robot."""
    robot = load_scenario(LOG.meta["scenario"]).robot
    config = replace(ControllerConfig(), robot_radius_m=robot.radius_m, goal_tolerance_m=robot.goal_tolerance_m,
                     limits=robot.limits, **changes)
    return ControllerHandler(make_controller(LOG.meta["controller"], config))


def test_the_recorded_commands_come_out_again():
    result = assert_replay(LOG, handler().handle, inputs=INPUTS, outputs=("cmd_vel",),
                           tolerance={"twist": 1e-9})  # m/s, rad/s
    assert result.compared["cmd_vel"] == 41  # scans at t = 0, 0.1, ..., 4.0 s


def test_a_changed_controller_is_caught_at_its_first_different_command():
    with pytest.raises(AssertionError, match=r"first: cmd_vel at t = \d+\.\d+ s: twist\.\S+ recorded"):
        assert_replay(LOG, handler(path_offset=False).handle, inputs=INPUTS, outputs=("cmd_vel",))
