"""`wolfnav replay LOG|--last [--rate R] [--loop] [--topic KEY]... [--exclude KEY]...`: the log back on the bus.

Every message is published byte for byte on its key (behind this replay's --namespace, not the
recorded one) at its recorded log_time offset divided by --rate (--rate 0: as fast as possible).
Latched keys (map, goal_pose, plan, tf_static) are published latched; cmd_vel goes out as
--cmd-vel-type says, converted when recorded as the other type (wolfnav.replay.core). `clock` is what the log recorded.
Before the first message the replay waits up to --wait-s for a subscriber to match any of its
keys, so that nothing is published into the void while zenoh is still routing.
"""
from __future__ import annotations

import argparse
import logging
import sys
import time

from wolfnav.bus.config import BusOptions
from wolfnav.bus.node import Node
from wolfnav.bus.service import add_service_arguments, run_service
from wolfnav.errors import InputError
from wolfnav.logs.latest import add_log_argument, chosen_log
from wolfnav.logs.reader import read_log
from wolfnav.replay.core import Item, duration_s, schedule

log = logging.getLogger("wolfnav.replay")
SPIN_S = 0.002  # sleep until this close to the deadline, then spin: ~0.1 ms timing error


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_log_argument(p)
    p.add_argument("--rate", type=float, default=1.0, help="speed against the recording (0: as fast as possible)")
    p.add_argument("--loop", action="store_true", help="start over at the end, until SIGINT")
    p.add_argument("--topic", action="append", default=[], metavar="KEY", help="replay only these keys")
    p.add_argument("--exclude", action="append", default=[], metavar="KEY", help="leave these keys out")
    p.add_argument("--wait-s", type=float, default=3.0, metavar="S",
                   help="wait up to this long for a subscriber before starting (default 3; 0: do not)")
    add_service_arguments(p)


def wait_until(deadline: float, stop) -> None:
    while not stop.is_set():
        left = deadline - time.perf_counter()
        if left <= 0:
            return
        if left > SPIN_S:
            stop.wait(left - SPIN_S)


def play(node: Node, items: list[Item], loop: bool, wait_s: float) -> int:

    pubs = {}
    for it in items:
        if it.key in pubs:
            continue
        if it.latched:
            pubs[it.key] = node.raw_publisher(it.key, latched=True)
        else:  # BLOCK: at --rate 0 a burst slows the replay down instead of being dropped by zenoh
            pubs[it.key] = node.raw_publisher(it.key, block=True)
    deadline = time.monotonic() + wait_s
    while wait_s > 0 and time.monotonic() < deadline and not node.stop.is_set():
        if any(getattr(p, "matching_status", None) is not None and p.matching_status.matching
               for p in pubs.values()):
            break
        node.stop.wait(0.005)
    sent = 0
    while not node.stop.is_set():
        start = time.perf_counter()
        for it in items:
            wait_until(start + it.offset_s, node.stop)
            if node.stop.is_set():
                break
            pubs[it.key].put(it.data)
            sent += 1
        if not loop:
            break
    log.info("replayed %d messages", sent)
    return 0


def main(args: argparse.Namespace) -> int:
    args.log = chosen_log(args, command="replay")
    rec = read_log(args.log)
    if rec.recovered:
        print(f"wolfnav replay: note: {rec.note}", file=sys.stderr)
    cmd_vel_type = BusOptions.from_args(args).cmd_vel_type
    items = schedule(rec.messages, args.rate, args.topic, args.exclude, cmd_vel_type)
    if not items:
        raise InputError("no messages to replay (check --topic/--exclude)", source=args.log)
    log.info("%d messages over %.1f s", len(items), duration_s(items))
    return run_service("replay", args, lambda node: play(node, items, args.loop, args.wait_s), strict=False)
