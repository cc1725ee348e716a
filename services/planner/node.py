"""`wolfnav planner`: the global planner as a bus service (a thin node over PlannerHandler).

Subscribes map, odom, goal_pose, controller/status; publishes plan and planner/status (both
latched) and rosout. All logic is in services/planner/handler.py; `--lockstep` turns off the
replans it would start itself (the lockstep controller asks for them instead, see the README).
"""
from __future__ import annotations

import argparse
import logging
import math
import time
from dataclasses import replace

from wolfnav import topics
from wolfnav.bus.node import Node
from wolfnav.bus.service import add_service_arguments, run_service
from wolfnav.errors import InputError
from wolfnav.params import add_params_argument, params_path
from wolfnav.planner.core import PLANNERS, SwarmPlanner
from wolfnav.planner.plan_cli import add_search_arguments, search_config
from wolfnav.world.scenario import robot_description
from wolfnav.planner.handler import PlannerHandler

SERVICE = "planner"
log = logging.getLogger("wolfnav.planner")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--planner", choices=sorted(PLANNERS), default="gsgwo", help="optimizer (default gsgwo, the paper's way, handing to gsgwo-guided what it finds no room for (--no-fallback: not))")
    p.add_argument("--seed", type=int, default=0, help="base seed; plan attempt i uses a seed derived from it and i")
    add_search_arguments(p)
    p.add_argument("--lockstep", action="store_true",
                   help="lockstep runs (wolfnav run --rate 0): no replans of its own when the robot strays; "
                        "the controller asks and waits for the answer")
    robot = p.add_mutually_exclusive_group()
    robot.add_argument("--robot-radius", type=float, metavar="R", help="robot radius in m (default 0.2)")
    robot.add_argument("--scenario", metavar="SCENARIO", help="take the robot radius from this scenario")
    add_params_argument(p)
    add_service_arguments(p)


def make_handler(args: argparse.Namespace) -> PlannerHandler:
    """The handler the options describe; InputError on a bad value."""
    path = params_path(args)
    scenario = None
    if args.scenario:
        from wolfnav.world.scenario import load_scenario  # raises InputError naming the file and field
        scenario = load_scenario(args.scenario)
    radius = robot_description(path, scenario).radius_m
    if args.robot_radius is not None:
        if not 0.0 < args.robot_radius < 100.0:
            raise InputError(f"must be a positive length in m, got {args.robot_radius}", field="--robot-radius")
        radius = args.robot_radius
    config = replace(search_config(args, path), robot_radius_m=radius)
    if args.lockstep and config.budget_ms > 0:
        # a wall-clock cap would make the plan depend on the machine's load: lockstep runs stay
        # deterministic, the evaluation budget (max_evaluations) still applies
        log.info("lockstep: budget_ms %g ignored", config.budget_ms)
        config = replace(config, budget_ms=0.0)
    return PlannerHandler(SwarmPlanner(args.planner, config), seed=args.seed, name=SERVICE, lockstep=args.lockstep)


# Waiting for the map with a goal in: ask the map's publishers again after these many seconds,
# doubling up to the last (a bounded wait per try, and never a stall on one lost history query)
MAP_REFETCH_S = (1.0, 2.0, 4.0, 8.0)


class Refetch:
    """When to ask again for a latched sample that has not come: after MAP_REFETCH_S[i] seconds of
    waiting, i counting the tries, the last interval repeating; reset once it is no longer awaited."""

    def __init__(self, intervals_s=MAP_REFETCH_S):
        self.intervals_s = intervals_s
        self.tries = 0
        self.next_s: float | None = None

    def due(self, waiting: bool, now_s: float) -> bool:
        if not waiting:
            self.tries, self.next_s = 0, None
            return False
        if self.next_s is None:
            self.next_s = now_s + self.intervals_s[0]
        if now_s < self.next_s:
            return False
        self.tries += 1
        self.next_s = now_s + self.intervals_s[min(self.tries, len(self.intervals_s) - 1)]
        return True


def serve(node: Node, handler: PlannerHandler) -> int:
    pubs = {key: node.publisher(key) for key in topics.publishes(SERVICE)}
    for key in topics.subscribes(SERVICE):
        node.subscribe(key)
    node.declare_alive()  # listening now: whoever waits on the token may publish map, odom, goal
    refetch = Refetch()
    while not node.stop.is_set():
        event = node.next_event(timeout_s=0.5)
        if refetch.due(handler.waiting_for_map, time.monotonic()):
            log.warning("a goal and no map yet: asking the map's publishers for it again (try %d)", refetch.tries)
            node.refetch("map")
        if event is None:
            continue
        with node.guard(event.key):
            for key, msg in handler.handle(event.key, event.msg):
                pubs[key].put(msg)
    return 0


def no_kernel_mid_run() -> None:
    """Lockstep: cost paths in numpy for the whole run unless the kernel is loaded before it (the
    guided planners'). The switch after KERNEL_AFTER_S came in the middle of a replan: numba's
    compile (a fresh checkout) or load took seconds on a loaded machine, longer than the lockstep
    controller waits for a replan's answer (1.5 s), and the run went on with the old plan (CI, two
    lockstep runs at once). numpy gives the same bits, so no result changes."""
    from wolfnav.planner import pathcost

    pathcost.KERNEL_AFTER_S = math.inf


def main(args: argparse.Namespace) -> int:
    handler = make_handler(args)  # bad options fail before any session opens
    from wolfnav.planner.plan_cli import load_planner

    if args.lockstep:
        no_kernel_mid_run()
    load_planner(args.planner)  # the guided planners' A* kernel before liveliness, not in the first plan
    return run_service(SERVICE, args, lambda node: serve(node, handler), token=False)
