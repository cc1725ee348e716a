"""`wolfnav goal [SCENARIO] [--x X --y Y [--yaw A]]`: publish one goal_pose and hold it.

What `wolfnav run` does itself after the graph's first phase is up, as a service of its own for
graphs run without the launcher (compose.yaml, a robot): goal_pose is latched, so the process
stays until SIGINT/SIGTERM and every late joiner (a restarted planner too) still gets the goal.
RViz's "2D Goal Pose" tool is the other way to give one.
"""
from __future__ import annotations

import argparse
import logging
import math

from wolfnav.bus.service import add_service_arguments, run_service
from wolfnav.errors import InputError


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", nargs="?", metavar="SCENARIO",
                   help="take the goal from this scenario file or packaged name")
    p.add_argument("--x", type=float, metavar="M", help="goal x [m] (instead of a scenario)")
    p.add_argument("--y", type=float, metavar="M", help="goal y [m]")
    p.add_argument("--yaw", type=float, default=0.0, metavar="RAD", help="goal heading [rad] (default 0)")
    p.add_argument("--frame", default="odom", help="header frame_id (default odom, the frame odom poses are in)")
    add_service_arguments(p)


def goal_of(args: argparse.Namespace) -> tuple[float, float, float]:
    """(x, y, yaw) from the options; InputError when they are missing, mixed or not finite."""
    if args.scenario is not None:
        if args.x is not None or args.y is not None:
            raise InputError("give a scenario or --x/--y, not both", field="--x")
        from wolfnav.world.scenario import load_scenario
        gx, gy = load_scenario(args.scenario).robot.goal
        return float(gx), float(gy), args.yaw
    if args.x is None or args.y is None:
        raise InputError("give a scenario, or both --x and --y", field="--x" if args.x is None else "--y")
    for name, v in (("--x", args.x), ("--y", args.y), ("--yaw", args.yaw)):
        if not math.isfinite(v):
            raise InputError(f"must be a finite number, not {v}", field=name)
    return args.x, args.y, args.yaw


def main(args: argparse.Namespace) -> int:
    from wolfnav.schemas import messages as m
    x, y, yaw = goal_of(args)  # bad input fails here, before any session opens

    def loop(node) -> int:
        node.publisher("goal_pose").put(m.pose_stamped(0.0, x, y, yaw, frame_id=args.frame))
        logging.getLogger("wolfnav.goal").info("goal_pose (%.3f, %.3f, %.3f) in %s, held until stopped",
                                               x, y, yaw, args.frame)
        node.wait_stopped()
        return 0

    return run_service("goal", args, loop)
