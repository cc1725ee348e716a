"""`wolfnav viz [-o FILE.rrd]`: the same Rerun logging as `wolfnav view`, live from the bus.

Every key of services/topics.py under the namespace (late-joiner caches of map, goal_pose, plan
included) is decoded and handed to wolfnav.viz.rerun_log.RerunLogger in the service loop. With a
display and no -o it spawns the viewer; otherwise it saves to -o (default logs/viz-<UTC time>.rrd).
"""
from __future__ import annotations

import argparse
import logging
import os

from wolfnav.schemas import codec, validate
from wolfnav import topics
from wolfnav.bus.inbox import Inbox
from wolfnav.bus.node import Node
from wolfnav.bus.service import add_service_arguments, run_service
from wolfnav.recorder.node import default_path
from wolfnav.viz.rerun_log import RerunLogger, has_display

log = logging.getLogger("wolfnav.viz")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--output", metavar="FILE.rrd", help="save to this .rrd instead of spawning the viewer")
    p.add_argument("--robot-radius", type=float, default=0.2, metavar="M", help="footprint radius (default 0.2)")
    add_service_arguments(p)


def serve(node: Node, viz: RerunLogger) -> int:
    inbox = Inbox()  # not SimpleQueue's own timed wait (wolfnav.bus.inbox)
    node.wake_hooks.append(inbox.wake)
    node.subscribe_raw("**", lambda key, payload, _ns: inbox.put((key, payload)), history=True)
    shown = 0

    def draw(key: str, payload: bytes) -> int:
        if key not in topics.TOPICS:
            return 0
        try:
            msg = validate.decode(node.key_type(key), payload)  # cmd_vel: as --cmd-vel-type says
        except codec.DecodeError:
            node.dropped[key] += 1
            return 0
        with node.guard(key):
            return viz.log_message(key, msg)
        return 0  # it raised: the guard counted and logged it

    while not node.stop.is_set():
        item = inbox.get(0.1)
        if item is not None:
            shown += draw(*item)
    for item in inbox.drain():  # stopping: what had arrived is drawn (a wake-up tick ends nothing)
        shown += draw(*item)
    inbox.close()
    viz.rec.flush()
    log.info("logged %d messages to Rerun", shown)
    return 0


def main(args: argparse.Namespace) -> int:
    import rerun as rr

    rec = rr.RecordingStream("wolfnav")
    if args.output is None and has_display():
        rec.spawn()
    else:
        out = args.output or default_path("viz-").replace(".mcap", ".rrd")
        if os.path.dirname(out):
            os.makedirs(os.path.dirname(out), exist_ok=True)
        rec.save(out)
        log.info("saving to %s", out)
    viz = RerunLogger(rec, robot_radius_m=args.robot_radius)
    return run_service("viz", args, lambda node: serve(node, viz))
