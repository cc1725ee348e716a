"""Replay regression: the recorded scans, odoms, goal and plan through the controller's handler give
the recorded cmd_vel again, byte for byte (the pattern to copy for your own logs: tests/data/README.md)."""
from __future__ import annotations

from wolfnav.schemas import codec
from wolfnav.controller import make_controller
from wolfnav.controller.handler import ControllerHandler
from wolfnav.logs.reader import read_log
from wolfnav.world.scenario import load_scenario
from tests.data.make_recording import controller_config
from tests.procs import REPO

INPUTS = ("odom", "scan", "plan", "goal_pose")


def test_recorded_commands_come_out_again_exactly():
    log = read_log(REPO / "tests" / "data" / "paper-s1.mcap")
    scenario = load_scenario(log.meta["scenario"])
    handler = ControllerHandler(make_controller(log.meta["controller"], controller_config(scenario)))
    recorded = {m.decode().header.stamp.sec * 10**9 + m.decode().header.stamp.nanosec: m.data
                for m in log.of("cmd_vel")}
    replayed = {}
    for msg in log.messages:
        if msg.key in INPUTS:
            for key, out in handler.handle(msg.key, msg.decode()):
                if key == "cmd_vel":
                    replayed[out.header.stamp.sec * 10**9 + out.header.stamp.nanosec] = codec.encode(
                        "geometry_msgs/msg/TwistStamped", out)
    assert len(recorded) == len(log.of("scan")) > 100
    assert replayed == recorded
