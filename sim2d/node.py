"""`wolfnav sim SCENARIO`: the simulator as a bus service.

A thin node: it opens the session, declares what services/topics.py lets `sim` publish and
subscribe, hands every event to wolfnav.sim2d.handler.SimHandler, publishes what the handler returns and
paces the 0.01 s physics steps against the wall clock:

    --rate R > 0   step k runs at wall time start + k · 0.01 / R; if the node falls more than
                   LAG_S behind it logs once and re-bases (as fast as it can, no catch-up burst)
    --rate 0       lockstep: no pacing; each control tick waits up to --lockstep-timeout wall
                   seconds for its cmd_vel (the protocol is in sim2d/handler.py). Before the
                   first plan it idles without bound, republishing t = 0 (a sim alone waits for
                   its planner); `wolfnav run` ends a run whose time does not start or stops
                   (wolfnav.launcher.monitor's stall rule)
    --hold-for S,..  lockstep: time does not advance while one of these services, once seen alive,
                   has lost its liveliness token (a recorder or controller being restarted), up
                   to HOLD_MAX_S wall seconds per absence; so a restart loses no sim time from the
                   recording and the robot does not drive on blind. `wolfnav run` holds for its
                   recorder and controller.
"""
from __future__ import annotations

import argparse
import logging
import math
import time

from wolfnav import topics
from wolfnav.bus.node import Node
from wolfnav.bus.service import add_service_arguments, run_service
from wolfnav.errors import InputError
from wolfnav.sim2d.handler import SimHandler
from wolfnav.params import add_params_argument, load_section, params_path
from wolfnav.sim2d.params import SimParams
from wolfnav.world.scenario import DEFAULT_SCENARIO, load_scenario, robot_description, with_robot
from wolfnav.sim2d.world import Sim

log = logging.getLogger("wolfnav.sim")

IDLE_PERIOD_S = 0.1  # lockstep, before the first plan: republish t = 0 this often [s wall]
LAG_S = 0.25  # behind the wall clock by more than this [s wall]: cannot keep up
LOCKSTEP_TIMEOUT_S = SimParams().lockstep_timeout_s
HOLD_MAX_S = 10.0  # lockstep: longest wait for a held service to come back [s wall]; below the
                   # launcher's 20 s stall rule, so a service that never returns ends nothing by itself


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO, metavar="SCENARIO",
                   help=f"scenario file or packaged name (default {DEFAULT_SCENARIO}; `wolfnav scenarios`)")
    p.add_argument("--rate", type=float, default=1.0, metavar="R",
                   help="sim speed against the wall clock: 1 real time (default), R x real time, "
                        "0 lockstep with the controller (deterministic)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the lidar noise (default 0)")
    p.add_argument("--lockstep-timeout", type=float, metavar="S",
                   help=f"lockstep: wall seconds a tick waits for its cmd_vel (default {LOCKSTEP_TIMEOUT_S:g})")
    p.add_argument("--hold-for", default="", metavar="S,...",
                   help="lockstep: hold time while one of these services (once seen alive) is gone, "
                        f"up to {HOLD_MAX_S:g} s wall each time (e.g. recorder,controller; default none)")
    p.add_argument("--continue-on-collision", action="store_true",
                   help="lockstep: time goes on after a contact (default: it stops at the control tick "
                        "after the first contact, as it does at the goal)")
    add_params_argument(p)
    add_service_arguments(p)


def main(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.rate) and args.rate >= 0.0):
        raise InputError(f"must be a finite number >= 0, not {args.rate}", field="--rate")
    path = params_path(args)
    timeout_s = load_section(path, "sim", SimParams()).lockstep_timeout_s
    if args.lockstep_timeout is not None:
        if not (math.isfinite(args.lockstep_timeout) and args.lockstep_timeout > 0.0):
            raise InputError(f"must be a finite number > 0, not {args.lockstep_timeout}", field="--lockstep-timeout")
        timeout_s = args.lockstep_timeout
    hold_for = hold_list(args.hold_for)
    scenario = load_scenario(args.scenario)  # bad input fails here, before any session opens
    robot = robot_description(path, scenario)
    scenario = with_robot(scenario, robot)  # the parameters file's robot, if any
    sim = Sim(scenario, args.seed)  # built before the session opens (while a launcher holds the sim back)
    return run_service("sim", args, lambda node: serve(node, sim, args.rate, timeout_s, not args.continue_on_collision,
                                                       hold_for, robot.lidar_pose), token=False)


def hold_list(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    for n in names:
        if n not in topics.SERVICES:
            raise InputError(f"unknown service {n!r} (one of {', '.join(sorted(topics.SERVICES))})",
                             field="--hold-for")
    return names


def serve(node: Node, sim: Sim, rate: float, lockstep_timeout_s: float = LOCKSTEP_TIMEOUT_S,
          stop_on_collision: bool = True, hold_for: tuple[str, ...] = (),
          lidar_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> int:
    """Run the sim on `node` until node.stop is set."""
    handler = SimHandler(sim, lockstep=rate == 0.0, dropped_commands=lambda: node.dropped["cmd_vel"],
                         lidar_pose=lidar_pose)
    pubs = {key: node.publisher(key) for key in topics.publishes("sim")}
    for key in topics.subscribes("sim"):
        node.subscribe(key)
    node.declare_alive()  # listening now (plan, goal_pose, cmd_vel)

    def publish(msgs: list) -> None:
        for key, msg in msgs:
            if key == "rosout":
                log.warning(msg.msg)
            pubs[key].put(msg)

    def feed(event) -> None:
        if event is not None:
            with node.guard(event.key):
                publish(handler.on_message(event.key, event.msg))

    if handler.lockstep:
        _wait_for_plan(node, handler, publish, feed)
    if node.stop.is_set():
        return 0
    publish(handler.start())
    log.info("%s: running (%s)", sim.scenario.name, "lockstep" if handler.lockstep else f"rate {rate:g}")
    if handler.lockstep:
        hold = _Hold(node, hold_for)
        _lockstep(node, handler, publish, feed, lockstep_timeout_s, stop_on_collision, hold)
    else:
        _paced(node, handler, publish, feed, rate)
    return 0


def _wait_for_plan(node: Node, handler: SimHandler, publish, feed) -> None:
    """Republish t = 0 (running = false) every IDLE_PERIOD_S until the first plan."""
    next_s = time.monotonic()
    while not handler.ready and not node.stop.is_set():
        now = time.monotonic()
        if now >= next_s:
            publish(handler.idle())
            next_s = now + IDLE_PERIOD_S
        feed(node.next_event(max(next_s - now, 1e-4)))


class _Hold:
    """Which --hold-for services are gone (seen alive once, token lost since)."""

    def __init__(self, node: Node, services: tuple[str, ...]):
        self.wanted = set(services)
        self.seen: set[str] = set()
        self.alive: set[str] = set()
        if self.wanted:
            node.watch_alive(self._on_alive)

    def _on_alive(self, service: str, up: bool) -> None:
        if service in self.wanted:
            if up:
                self.seen.add(service)
                self.alive.add(service)
            else:
                self.alive.discard(service)

    def gone(self) -> list[str]:
        return sorted(self.seen - self.alive)


def _hold(node: Node, handler: SimHandler, hold: _Hold, publish, feed) -> None:
    """Time stands while a held service is gone, up to HOLD_MAX_S; events are still taken."""
    gone = hold.gone()
    if not gone:
        return
    publish([handler.log(f"lockstep: time held at t = {handler.t:.2f} s: {', '.join(gone)} gone", handler.t)])
    start = time.monotonic()
    while hold.gone() and not node.stop.is_set():
        left = start + HOLD_MAX_S - time.monotonic()
        if left <= 0:
            publish([handler.log(f"lockstep: {', '.join(hold.gone())} not back after {HOLD_MAX_S:g} s: "
                                 "time goes on without", handler.t)])
            hold.seen -= set(hold.gone())
            return
        feed(node.next_event(min(left, 0.05)))
    log.info("lockstep: time goes on at t = %.2f s after %.2f s held", handler.t, time.monotonic() - start)


def _lockstep(node: Node, handler: SimHandler, publish, feed, timeout_s: float,
              stop_on_collision: bool = True, hold: _Hold | None = None) -> None:
    at_tick = False  # just past a control tick: the pose is the one its sim/status reported
    while not node.stop.is_set():
        if handler.awaiting is None:
            ended = at_tick and ("goal reached" if handler.goal_reached() else (
                "contact" if stop_on_collision and handler.sim.collisions else None))
            if ended:
                # The run is over: time stops here (that tick's sim/status reported it), so that two
                # lockstep runs record the same sequence however long the launcher takes to stop
                # everyone; after a contact the launcher ends the run unless told to go on.
                log.info("%s at t = %.2f s: lockstep time stops", ended, handler.t)
                while not node.stop.is_set():
                    feed(node.next_event(0.1))
                return
            if at_tick and hold is not None:
                _hold(node, handler, hold, publish, feed)
            at_tick = False
            publish(handler.step())
            continue
        at_tick = True
        deadline = time.monotonic() + timeout_s
        while handler.awaiting is not None and not node.stop.is_set():
            left = deadline - time.monotonic()
            event = node.next_event(left) if left > 0 else None
            if event is None:
                if not node.stop.is_set():
                    publish(handler.lockstep_timeout())
                break
            feed(event)


def _paced(node: Node, handler: SimHandler, publish, feed, rate: float) -> None:
    wall_step_s = handler.sim.step_s / rate
    base_wall, base_steps = time.monotonic(), handler.sim.steps
    warned = False
    while not node.stop.is_set():
        now = time.monotonic()
        due = base_wall + (handler.sim.steps - base_steps + 1) * wall_step_s
        if now < due:
            feed(node.next_event(due - now))
            continue
        for event in node.drain():
            feed(event)
        if now - due > LAG_S:
            if not warned:
                warned = True
                publish([handler.log(f"cannot keep up with --rate {rate:g}: running as fast as it can")])
            base_wall, base_steps = now, handler.sim.steps
        publish(handler.step())
