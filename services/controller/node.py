"""`wolfnav controller`: the local controller as a bus service (a thin node over ControllerHandler).

Subscribes scan, odom, plan, goal_pose; answers every scan on cmd_vel, local_plan and
controller/status. All logic is in services/controller/handler.py; this loop only adds the
pairing wait: a scan whose odom (same stamp) has not arrived yet waits up to ODOM_WAIT_S of wall
time for it, handling other events meanwhile, and then goes ahead with the latest odom.
"""
from __future__ import annotations

import argparse
import time
from collections import deque
from dataclasses import replace

from services import topics
from services.bus.node import Event, Node
from services.bus.service import add_service_arguments, run_service
from services.controller.config import ControllerConfig
from services.controller.core import CONTROLLERS, make_controller
from services.controller.handler import ControllerHandler
from services.errors import InputError

SERVICE = "controller"
ODOM_WAIT_S = 0.05  # wall time a scan waits for the odom of its stamp


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--controller", choices=CONTROLLERS, default="idwa", help="default idwa")
    p.add_argument("--scenario", metavar="SCENARIO",
                   help="take robot radius, limits and goal tolerance from this scenario")
    p.add_argument("--robot-radius", type=float, metavar="R", help="robot radius in m (default 0.2)")
    p.add_argument("--goal-tolerance", type=float, metavar="T", help="goal tolerance in m (default 0.25)")
    p.add_argument("--no-adaptive-speed", action="store_true", help="idwa ablation: fixed speed weight, no ξ (29)")
    p.add_argument("--no-path-offset", action="store_true", help="idwa ablation: no offset term Mis (30)-(32)")
    add_service_arguments(p)


def make_config(args: argparse.Namespace) -> ControllerConfig:
    """The ControllerConfig the options describe; InputError naming the option on a bad value."""
    cfg = ControllerConfig(adaptive_speed=not args.no_adaptive_speed, path_offset=not args.no_path_offset)
    if args.scenario:
        if args.robot_radius is not None or args.goal_tolerance is not None:
            raise InputError("give either --scenario or --robot-radius/--goal-tolerance, not both",
                             field="--scenario")
        from sim2d.scenario import load_scenario  # raises InputError naming the file and field

        robot = load_scenario(args.scenario).robot
        return replace(cfg, robot_radius_m=robot.radius_m, goal_tolerance_m=robot.goal_tolerance_m,
                       limits=robot.limits)
    for flag, name, value in (("--robot-radius", "robot_radius_m", args.robot_radius),
                              ("--goal-tolerance", "goal_tolerance_m", args.goal_tolerance)):
        if value is None:
            continue
        if not 0.0 < value < 100.0:
            raise InputError(f"must be a positive length in m, got {value}", field=flag)
        cfg = replace(cfg, **{name: value})
    return cfg


def serve(node: Node, handler: ControllerHandler, odom_wait_s: float = ODOM_WAIT_S) -> int:
    pubs = {key: node.publisher(key) for key in topics.publishes(SERVICE)}
    for key in topics.subscribes(SERVICE):
        node.subscribe(key)
    later: deque[Event] = deque()  # scans that arrived while an earlier one waited for its odom
    while not node.stop.is_set():
        event = later.popleft() if later else node.next_event(timeout_s=0.5)
        if event is None:
            continue
        if event.key == "scan":
            _await_odom(node, handler, event, later, odom_wait_s)
        for key, msg in handler.handle(event.key, event.msg):
            pubs[key].put(msg)
    return 0


def _await_odom(node: Node, handler: ControllerHandler, scan: Event, later: deque, wait_s: float) -> None:
    """Handle events until the scan's own odom is buffered or wait_s has passed."""
    stamp = scan.msg.header.stamp
    deadline = time.monotonic() + wait_s
    while not handler.has_odom_at(stamp):
        left = deadline - time.monotonic()
        if left <= 0:
            return
        event = node.next_event(timeout_s=left)
        if event is None:
            return
        if event.key == "scan":
            later.append(event)
        else:
            handler.handle(event.key, event.msg)


def main(args: argparse.Namespace) -> int:
    handler = ControllerHandler(make_controller(args.controller, make_config(args)))
    return run_service(SERVICE, args, lambda node: serve(node, handler))
