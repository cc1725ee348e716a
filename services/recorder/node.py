"""`wolfnav recorder`: every key under the namespace into a rosbag2 MCAP bag (docs/interfaces.md §4).

zenoh's callback only stamps and queues (an unbounded queue: nothing is dropped, memory absorbs
bursts); the service loop writes, flushes every `--flush-s` (default 0.5 s, so a SIGKILL loses
at most that much) and, on SIGINT/SIGTERM, goes on taking what still arrives until the bus has
been quiet for `drain_quiet_s` (at most `drain_max_s`), drains the queue, writes the per-key counts
as metadata, the summary and the index, logs the counts and exits 0. The quiet wait is for what is
still on its way when the run ends: on a loaded machine the sim's messages reached the recorder up
to 3 s of wall time after the controller's (a lockstep run ran ahead of its recording), and a
recorder that closed at once lost the end of the run (bench nav: barn-203, large-0100). The
`wolfnav` metadata record holds the namespace, every --meta and, under `params`, the resolved
parameters (YAML).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import logging
import os
import threading
import time
from dataclasses import replace

from wolfnav.bus.inbox import Inbox
from wolfnav.bus.node import Node
from wolfnav.bus.service import add_service_arguments, run_service
from wolfnav.errors import InputError
from wolfnav.params import add_params_argument, load_section, params_path
from wolfnav.recorder.core import Recorder, RecorderParams
from wolfnav.recorder.writer import LogWriter

log = logging.getLogger("wolfnav.recorder")
PARAMS_META = "params"  # key in the file's `wolfnav` metadata record: the resolved parameters, YAML


def default_path(prefix: str = "") -> str:
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return os.path.join("logs", f"{prefix}{stamp}.mcap")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--output", metavar="PATH",
                   help="NAME.mcap: that MCAP file and the rosbag2 bag folder NAME/ beside it; NAME: only the "
                        "bag folder NAME/ (metadata.yaml, NAME_0.mcap), as ros2 bag record -o (default "
                        "logs/<UTC time>.mcap)")
    p.add_argument("--flush-s", type=float, metavar="S",
                   help="close the current chunk at least this often [s] (default the recorder section's, 0.5)")
    p.add_argument("--meta", action="append", default=[], metavar="KEY=VALUE",
                   help="extra metadata for the file (e.g. scenario=paper-dyn-1 robot_radius_m=0.2), repeatable")
    add_params_argument(p)
    add_service_arguments(p)


def parse_meta(items: list[str]) -> dict[str, str]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise InputError(f"{item!r} is not KEY=VALUE", field="--meta")
        out[key] = value
    return out


def record(node: Node, path: str, meta: dict[str, str], params: RecorderParams = RecorderParams()) -> int:
    wall_minus_mono = time.time_ns() - time.monotonic_ns()  # log_time: wall clock at arrival
    inbox = Inbox()  # of (key, payload, log_time_ns); not SimpleQueue's own timed wait (wolfnav.bus.inbox)
    try:
        writer = LogWriter(path, node.namespace,
                           {"recorder.start_ns": str(time.time_ns()), "cmd_vel_type": node.options.cmd_vel_type, **meta},
                           types={"cmd_vel": node.key_type("cmd_vel")})
    except OSError as exc:
        raise InputError(exc.strerror or str(exc), source=path, field="--output") from None
    rec = Recorder(writer, params.flush_s)
    gate = threading.Lock()  # zenoh may call from several threads; and nothing counts after closing
    closing = False

    last_arrival = [time.monotonic()]

    def on_raw(key: str, payload: bytes, recv_ns: int) -> None:
        with gate:
            if closing:
                return
            rec.received[key] += 1
            last_arrival[0] = time.monotonic()
            inbox.put((key, payload, recv_ns + wall_minus_mono))

    def write(item: tuple[str, bytes, int]) -> None:
        with node.guard(item[0]):
            rec.on_message(*item)

    def take(timeout_s: float) -> bool:
        item = inbox.get(timeout_s)
        if item is None:
            return False
        write(item)
        return True

    node.wake_hooks.append(inbox.wake)  # a stop ends the loop's wait at once
    node.subscribe_raw("**", on_raw, history=True)
    node.declare_alive()  # only now: a lockstep sim holding for the recorder may go on
    log.info("recording %s into %s", f"{node.namespace}/**" if node.namespace else "**", path)
    while not node.stop.is_set():
        take(0.05)
        rec.tick(time.monotonic_ns())
        node.stop_check()  # the launcher's stop pipe, polled here too (bus/service.py)
    # stopping: what is still on its way comes in until the bus is quiet (bounded), then nothing
    # more is taken and whatever is queued goes in
    t_stop = time.monotonic()
    log.info("stopping: %d messages queued; taking what still arrives until %.1f s of quiet (at most %.1f s)",
             inbox.qsize(), params.drain_quiet_s, params.drain_max_s)
    while time.monotonic() - t_stop < params.drain_max_s:
        if not take(0.02) and time.monotonic() - last_arrival[0] >= params.drain_quiet_s:
            break
        rec.tick(time.monotonic_ns())
    if time.monotonic() - last_arrival[0] < params.drain_quiet_s:
        log.info("stopping after %.1f s with messages still arriving", params.drain_max_s)
    with gate:
        closing = True
    left = inbox.qsize()
    for item in inbox.drain():
        write(item)
    inbox.close()
    rec.finish()
    log.info("stopped %.2f s after the stop: %d queued at the close, written", time.monotonic() - t_stop, left)
    counts = ", ".join(f"{k} {rec.received[k]}/{rec.written[k]}" for k in sorted(rec.written))
    log.info("finished %s: received/written per key: %s", path, counts or "nothing")
    bad = rec.mismatched()
    if bad:
        log.error("received and written differ for %s", ", ".join(sorted(bad)))
        return 1
    return 0


def resolved_params(params_file: str | None, meta: dict[str, str]) -> str:
    """The parameters the run's services resolve, as `wolfnav params dump` prints them: the
    defaults, the robot of the scenario named in the metadata (when it is one), the file."""
    from wolfnav.params_cli import resolved_yaml
    from wolfnav.world.scenario import resolve

    scenario = meta.get("scenario")
    if scenario and not resolve(scenario).is_file():
        scenario = None  # free text, not a scenario: the defaults' robot
    return resolved_yaml(params_file, scenario)


def main(args: argparse.Namespace) -> int:
    path = args.output or default_path()
    params_file = params_path(args)
    params = load_section(params_file, "recorder", RecorderParams())
    if args.flush_s is not None:
        if not args.flush_s > 0:
            raise InputError(f"must be > 0, got {args.flush_s}", field="--flush-s")
        params = replace(params, flush_s=args.flush_s)
    meta = parse_meta(args.meta)
    meta[PARAMS_META] = resolved_params(params_file, meta)  # a bad file fails here, before anything is written
    folder = os.path.dirname(path)
    if folder:
        os.makedirs(folder, exist_ok=True)
    return run_service("recorder", args, lambda node: record(node, path, meta, params), token=False)
