"""`wolfnav controller`: the local controller as a bus service (a thin node over ControllerHandler).

Subscribes scan, odom, plan, goal_pose, planner/status; answers every scan on cmd_vel, local_plan
and controller/status. All logic is in services/controller/handler.py; this loop only adds
bounded waits, handling other events meanwhile (a scan that arrives meanwhile waits behind; only
the newest is kept, an older one could only be answered too late):
- pairing: a scan whose odom (same stamp) has not arrived yet waits up to ODOM_WAIT_S of wall time
  for it (LOCKSTEP_ODOM_WAIT_S with --lockstep, where it is certainly coming), then goes ahead with
  the latest odom;
- with --lockstep, the replan handshake: a step that asks for a replan has published its status;
  its cmd_vel waits up to REPLAN_WAIT_S for the planner's answer (handler.awaiting_replan);
- with --lockstep, a scan without plan or goal waits for them while one is on its way
  (handler.waiting_plan): up to PLAN_WAIT_S for the first plan (the sim's time has not started),
  up to NEW_PLAN_WAIT_S for a later one (below the sim's tick timeout, so the tick is answered).
A scan is dropped (counted in node.dropped["scan#superseded"]) when a newer one is already queued:
a controller that fell behind (stopped, starved of CPU) answers the newest scan only.

cmd_vel goes out as the bus's --cmd-vel-type says: the handler's TwistStamped, or its plain Twist.
A Twist has no stamp, so a lockstep sim takes any Twist as the answer to its open tick; the node
therefore sends one Twist per scan stamp (the handler answers a republished t = 0 scan again, which
as a Twist would close the sim's next tick with the last one's command).
"""
from __future__ import annotations

import argparse
import time
from collections import deque
from dataclasses import replace

from wolfnav import topics
from wolfnav.bus.node import Event, Node
from wolfnav.bus.service import add_service_arguments, run_service
from wolfnav.controller.config import PARAMS_SKIP, ControllerConfig
from wolfnav.controller.core import CONTROLLERS, make_controller
from wolfnav.controller.handler import ControllerHandler
from wolfnav.controller.variants import add_variant_arguments
from wolfnav.errors import InputError
from wolfnav.params import add_params_argument, load_section, params_path
from wolfnav.world.scenario import robot_description

SERVICE = "controller"
ODOM_WAIT_S = 0.05  # wall time a scan waits for the odom of its stamp
LOCKSTEP_ODOM_WAIT_S = 1.0  # the same in lockstep: the sim sent odom(t) before scan(t) and waits
# Wall time a held cmd_vel waits for the planner's answer. Below the sim's lockstep timeout (2 s),
# so that even a slow answer closes the tick it belongs to; a plan takes ~0.05-0.6 s.
REPLAN_WAIT_S = 1.5
PLAN_WAIT_S = 10.0  # lockstep: a scan without plan or goal waits this long for the first plan (the sim does too)
NEW_PLAN_WAIT_S = REPLAN_WAIT_S  # lockstep: the same for the plan of a new goal, while the sim's tick waits
LATER_SCANS = 1  # scans kept while an earlier one waits: the newest wins


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--controller", choices=CONTROLLERS, default="idwa", help="default idwa")
    p.add_argument("--scenario", metavar="SCENARIO",
                   help="take robot radius, limits and goal tolerance from this scenario (a parameters "
                        "file's robot section goes over it)")
    p.add_argument("--robot-radius", type=float, metavar="R", help="robot radius in m (default 0.2)")
    p.add_argument("--goal-tolerance", type=float, metavar="T", help="goal tolerance in m (default 0.25)")
    add_variant_arguments(p)
    p.add_argument("--lockstep", action="store_true",
                   help="lockstep runs (wolfnav run --rate 0): hold a step's cmd_vel until the planner "
                        f"answers its replan request (at most {REPLAN_WAIT_S:g} s)")
    add_params_argument(p)
    add_service_arguments(p)


def make_config(args: argparse.Namespace) -> ControllerConfig:
    """The ControllerConfig of the defaults, the scenario's robot, the parameters file (`robot` and
    `controller`) and the options, each over the one before; InputError naming the option or field."""
    if args.scenario and (args.robot_radius is not None or args.goal_tolerance is not None):
        raise InputError("give either --scenario or --robot-radius/--goal-tolerance, not both", field="--scenario")
    path = params_path(args)
    scenario = None
    if args.scenario:
        from wolfnav.world.scenario import load_scenario  # raises InputError naming the file and field

        scenario = load_scenario(args.scenario)
    robot = robot_description(path, scenario)
    cfg = load_section(path, SERVICE, ControllerConfig(), PARAMS_SKIP)
    cfg = replace(cfg, robot_radius_m=robot.radius_m, goal_tolerance_m=robot.goal_tolerance_m, limits=robot.limits)
    if args.no_adaptive_speed:
        cfg = replace(cfg, adaptive_speed=False)
    if args.no_path_offset:
        cfg = replace(cfg, path_offset=False)
    if getattr(args, "predict_motion", None) is not None:
        cfg = replace(cfg, predict_motion=args.predict_motion)
    if not getattr(args, "turn_back", True):
        cfg = replace(cfg, turn_back_hypothesis=False)
    if getattr(args, "braking_admissibility", False):
        cfg = replace(cfg, braking_admissibility=True)
    for flag, name, value in (("--robot-radius", "robot_radius_m", args.robot_radius),
                              ("--goal-tolerance", "goal_tolerance_m", args.goal_tolerance)):
        if value is None:
            continue
        if not 0.0 < value < 100.0:
            raise InputError(f"must be a positive length in m, got {value}", field=flag)
        cfg = replace(cfg, **{name: value})
    return cfg


def serve(node: Node, handler: ControllerHandler, odom_wait_s: float | None = None,
          replan_wait_s: float = REPLAN_WAIT_S) -> int:
    if odom_wait_s is None:
        odom_wait_s = LOCKSTEP_ODOM_WAIT_S if handler.lockstep else ODOM_WAIT_S
    pubs = {key: node.publisher(key) for key in topics.publishes(SERVICE)}
    for key in topics.subscribes(SERVICE):
        node.subscribe(key)
    node.declare_alive()  # listening now: a lockstep sim holding for the controller may go on
    plain = pubs["cmd_vel"].typename == topics.TWIST
    last_twist_ns = [None]  # stamp of the last scan answered with a Twist

    def publish(msgs) -> None:
        for key, msg in msgs:
            if key == "cmd_vel" and plain:
                ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                if ns == last_twist_ns[0]:
                    continue
                last_twist_ns[0], msg = ns, msg.twist
            pubs[key].put(msg)

    later: deque[Event] = deque(maxlen=LATER_SCANS)  # scans that arrived while an earlier one waited
    while not node.stop.is_set():
        event = later.popleft() if later else node.next_event(timeout_s=0.5)
        if event is None:
            continue
        if event.key == "scan" and (later or node.has_queued("scan")):
            # A newer scan is already here (the controller fell behind: a stop, a slow step):
            # answering this one would steer by the past and flood the base with stale commands.
            node.note_dropped("scan", "a scan older than the newest one", count_as="scan#superseded")
            continue
        with node.guard(event.key):
            if event.key == "scan":
                _wait(node, handler, lambda: handler.has_odom_at(event.msg.header.stamp), later, odom_wait_s,
                      publish)
            publish(handler.handle(event.key, event.msg))
            if handler.waiting_plan is not None:  # lockstep: a plan is on its way
                wait_s = PLAN_WAIT_S if handler.plan_expected_first else NEW_PLAN_WAIT_S
                if not _wait(node, handler, lambda: handler.waiting_plan is None, later, wait_s, publish):
                    publish(handler.plan_timeout())
            if handler.awaiting_replan is not None:  # lockstep: the status went out, the cmd_vel waits
                if not _wait(node, handler, lambda: handler.awaiting_replan is None, later, replan_wait_s, publish):
                    publish(handler.replan_timeout())
    return 0


def _wait(node: Node, handler: ControllerHandler, done, later: deque, wait_s: float, publish) -> bool:
    """Handle events (scans queue in `later`) until done() or wait_s has passed; done() at the end."""
    deadline = time.monotonic() + wait_s
    while not done():
        left = deadline - time.monotonic()
        if left <= 0 or node.stop.is_set():
            return False
        event = node.next_event(timeout_s=left)
        if event is None:
            return done()
        if event.key == "scan":
            later.append(event)
        else:
            with node.guard(event.key):
                publish(handler.handle(event.key, event.msg))
    return True


def main(args: argparse.Namespace) -> int:
    handler = ControllerHandler(make_controller(args.controller, make_config(args)), lockstep=args.lockstep)
    return run_service(SERVICE, args, lambda node: serve(node, handler), token=False)
