"""Make tests/data/<scenario>.mcap: a short run of the pure cores, written by the recorder's writer.

    python tests/data/make_recording.py                 # tests/data/paper-s1.mcap (the default)
    python tests/data/make_recording.py --scenario paper-dyn-1 --out /tmp/run.mcap

No bus and no wall clock: the sim handler (wolfnav.sim2d.handler.SimHandler) steps the world at real-time
stamps, the map is the rasterized scenario (wolfnav.mapserver.raster), the plan is one GSGWO
create_plan (wolfnav.planner.core) and the controller is wolfnav.controller.handler's
ControllerHandler over make_controller("idwa"), fed the messages *decoded from the bytes written*,
so a replay of the file through the same handler gives the recorded commands again, bit for bit.

log_time is a fixed epoch (2024-01-01T00:00:00Z) plus the sim time, plus 2 ms for the controller's
answers, so the file is the same byte for byte on every run.
"""
from __future__ import annotations

import argparse
import os
import sys
from dataclasses import replace
from pathlib import Path

if __package__ in (None, ""):  # run as a script: the repo root on the path
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from wolfnav.schemas import codec  # noqa: E402
from wolfnav.schemas import messages as m  # noqa: E402
from wolfnav import topics  # noqa: E402
from wolfnav.controller import ControllerConfig, make_controller  # noqa: E402
from wolfnav.controller.handler import ControllerHandler  # noqa: E402
from wolfnav.mapserver.raster import rasterize  # noqa: E402
from wolfnav.planner.core import create_plan  # noqa: E402
from wolfnav.recorder.writer import LogWriter  # noqa: E402
from wolfnav.sim2d.handler import SimHandler  # noqa: E402
from wolfnav.world.scenario import load_scenario  # noqa: E402
from wolfnav.sim2d.world import Sim  # noqa: E402

EPOCH_NS = 1_704_067_200 * 1_000_000_000  # 2024-01-01T00:00:00Z
CONTROL_LATENCY_NS = 2_000_000  # the controller "answers" 2 ms after the scan
DEFAULT_SCENARIO = "paper-s1"
HERE = Path(__file__).resolve().parent


def controller_config(scenario) -> ControllerConfig:
    """The controller node's --scenario config: the robot's radius, limits and goal tolerance."""
    r = scenario.robot
    return replace(ControllerConfig(), robot_radius_m=r.radius_m, goal_tolerance_m=r.goal_tolerance_m,
                   limits=r.limits)


def make(scenario_name: str, out: str, seed: int = 0, max_s: float = 20.0, after_goal_s: float = 1.0) -> dict:
    scenario = load_scenario(scenario_name)
    robot = scenario.robot
    meta = {"scenario": scenario.name, "seed": str(seed), "controller": "idwa", "planner": "gsgwo",
            "robot_radius_m": repr(robot.radius_m), "goal_tolerance_m": repr(robot.goal_tolerance_m),
            "made_by": "tests/data/make_recording.py"}
    writer = LogWriter(out, "", meta)
    ctrl = ControllerHandler(make_controller("idwa", controller_config(scenario)))
    sim = SimHandler(Sim(scenario, seed))
    seq = [0]

    def write(key: str, msg, t_s: float, later_ns: int = 0):
        """Encode, write, and hand the controller the decoded bytes (what a replay will see)."""
        data = codec.encode(topics.type_of(key), msg)
        seq[0] += 1
        writer.write(key, data, EPOCH_NS + int(round(t_s * 1e9)) + later_ns + seq[0])
        back = codec.decode(topics.type_of(key), data)
        for out_key, out_msg in ctrl.handle(key, back):
            data_out = codec.encode(topics.type_of(out_key), out_msg)
            seq[0] += 1
            writer.write(out_key, data_out, EPOCH_NS + int(round(t_s * 1e9)) + CONTROL_LATENCY_NS + seq[0])
            if out_key == "cmd_vel":
                sim.on_message("cmd_vel", codec.decode("geometry_msgs/msg/TwistStamped", data_out))

    grid = rasterize(scenario)
    write("map", m.occupancy_grid(0.0, grid.data, grid.resolution_m, grid.origin), 0.0)
    write("goal_pose", m.pose_stamped(0.0, *robot.goal), 0.0)
    result = create_plan(grid, robot.start, robot.goal, "gsgwo", seed)
    write("plan", m.path(0.0, result.path()), 0.0)
    reached_at = None
    batch = sim.start()
    while True:
        for key, msg in batch:
            write(key, msg, sim.t)
            if key == "sim/status" and msg.goal_reached and reached_at is None:
                reached_at = sim.t
        if sim.t >= max_s or (reached_at is not None and sim.t >= reached_at + after_goal_s):
            break
        batch = sim.step()
    writer.finish({"made_by": "tests/data/make_recording.py"})
    return {"out": out, "reached_at_s": reached_at, "end_s": sim.t, "collisions": len(sim.sim.collisions),
            "bytes": os.path.getsize(out)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default=DEFAULT_SCENARIO)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--max-s", type=float, default=20.0, help="stop at this sim time if the goal is not reached")
    p.add_argument("--out", default=None, help="default tests/data/<scenario>.mcap")
    a = p.parse_args(argv)
    print(make(a.scenario, a.out or str(HERE / f"{a.scenario}.mcap"), a.seed, a.max_s))
    return 0


if __name__ == "__main__":
    sys.exit(main())
