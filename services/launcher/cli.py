"""`wolfnav run [SCENARIO]`: every service as its own OS process, the robot driven to the goal,
everyone stopped, a summary printed (CONTRACT §2).

The launcher's own session is the router (on a free loopback port) that all services connect to;
peers then link directly by gossip. It starts the recorder, map server, planner, controller (and
viz) first, waits for their liveliness tokens, publishes the goal, and only then starts the sim,
so time starts with everyone listening. It supervises: a service that dies is restarted with
back-off (0.5 s, 1 s, 2 s; three tries), logged on rosout and so recorded. The sim is not
restarted: a new sim would be a new world, so its death ends the run as failed.
"""
from __future__ import annotations

import argparse
import datetime as dt
import json
import logging
import math
import os
import sys
import time
from pathlib import Path

from wolfnav.schemas import messages as m
from wolfnav.bus.stopsignal import on_stop_signals
from wolfnav.bus import BusOptions, Node
from wolfnav.bus.service import setup_logging
from wolfnav.controller.node import add_variant_arguments, variant_flags
from wolfnav.errors import InputError
from wolfnav.launcher.monitor import RunMonitor
from wolfnav.launcher.supervisor import ServiceProcess, stop_all
from wolfnav.netutil import free_port

STARTUP_TIMEOUT_S = 60.0  # wall seconds for every service to show its liveliness token
STALL_TIMEOUT_S = 30.0  # wall seconds without sim/status before the run counts as stalled
SETTLE_WAIT_S = 2.0  # wall seconds a run-ending sim/status waits for the odom of its stamp


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", nargs="?", default="paper-s2", metavar="SCENARIO",
                   help="scenario file or packaged name (default paper-s2; `wolfnav scenarios` lists them)")
    p.add_argument("--planner", choices=["gsgwo", "gwo", "pso"], default="gsgwo", help="global planner (default gsgwo)")
    p.add_argument("--controller", choices=["idwa", "dwa"], default="idwa", help="local controller (default idwa)")
    p.add_argument("--seed", type=int, default=0, help="seed for the planner and the lidar noise (default 0)")
    p.add_argument("--rate", type=float, default=1.0,
                   help="sim speed against the wall clock: 1 real time (default), 0 lockstep (deterministic)")
    p.add_argument("--timeout", type=float, default=120.0, metavar="S", help="sim seconds before giving up (default 120)")
    p.add_argument("--record", metavar="PATH", help="MCAP path (default logs/<scenario>-<UTC time>.mcap)")
    p.add_argument("--no-record", action="store_true", help="do not record")
    p.add_argument("--viz", action="store_true", help="start the Rerun viz service too")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object on the last line")
    p.add_argument("--continue-on-collision", action="store_true", help="a collision does not end the run")
    add_variant_arguments(p)
    p.add_argument("--namespace", default="", metavar="NS", help="key prefix for every service")
    p.add_argument("--service-logs", metavar="DIR", help="where each service's output goes (default beside the log)")
    p.add_argument("--quiet", action="store_true", help="no progress line")


def _utc_stamp() -> str:
    return dt.datetime.now(dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")


def _validate(args) -> None:
    if not (args.rate >= 0 and math.isfinite(args.rate)):
        raise InputError(f"must be a finite number >= 0, not {args.rate}", field="--rate")
    if not (args.timeout > 0 and math.isfinite(args.timeout)):
        raise InputError(f"must be a positive number of sim seconds, not {args.timeout}", field="--timeout")
    if args.record and args.no_record:
        raise InputError("--record and --no-record exclude each other", field="--record")


def _services(args, scenario, scenario_ref: str, record: Path | None, logs_dir: Path, env: dict) -> list[ServiceProcess]:
    def svc(name, argv, **kw):
        return ServiceProcess(name, argv, env, logs_dir / f"{name}.log", **kw)

    out = []
    if record is not None:
        out.append(svc("recorder", ["recorder", "-o", str(record), "--meta", f"scenario={scenario_ref}",
                                    "--meta", f"planner={args.planner}", "--meta", f"controller={args.controller}",
                                    "--meta", f"seed={args.seed}", "--meta", f"rate={args.rate:g}",
                                    "--meta", f"robot_radius_m={scenario.robot.radius_m:g}",
                                    "--meta", f"goal_tolerance_m={scenario.robot.goal_tolerance_m:g}"]))
    out.append(svc("mapserver", ["mapserver", scenario_ref]))
    out.append(svc("planner", ["planner", "--planner", args.planner, "--seed", str(args.seed), "--scenario", scenario_ref] + ["--lockstep"] * (args.rate == 0)))
    ctrl = ["controller", "--controller", args.controller, "--scenario", scenario_ref] + ["--lockstep"] * (args.rate == 0)
    ctrl += variant_flags(args)
    out.append(svc("controller", ctrl))
    if args.viz:
        viz = ["viz", "--robot-radius", f"{scenario.robot.radius_m:g}"]
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            # Headless: keep the live view as a file beside the log instead of a viewer window.
            viz += ["-o", str((record or logs_dir / scenario.name).with_suffix(".rrd"))]
        out.append(svc("viz", viz))
    out.append(svc("sim", ["sim", scenario_ref, "--rate", f"{args.rate:g}", "--seed", str(args.seed)], restartable=False))
    return out


class _Progress:
    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.tty = sys.stderr.isatty()
        self.last = 0.0

    def show(self, line: str, force: bool = False) -> None:
        if self.quiet:
            return
        now = time.monotonic()
        if self.tty and (force or now - self.last >= 0.2):
            sys.stderr.write("\r" + line + "\x1b[K")
            sys.stderr.flush()
            self.last = now
        elif not self.tty and (force or now - self.last >= 5.0):
            sys.stderr.write(line + "\n")
            self.last = now

    def end(self) -> None:
        if self.tty and not self.quiet:
            sys.stderr.write("\n")


def main(args: argparse.Namespace) -> int:
    from wolfnav.sim2d.scenario import load_scenario, resolve

    _validate(args)
    scenario = load_scenario(args.scenario)  # InputError -> exit 2 before anything starts
    scenario_ref = str(resolve(args.scenario))
    log = setup_logging("launcher")
    logging.getLogger("wolfnav.bus").setLevel(logging.ERROR)

    record = None if args.no_record else Path(args.record or f"logs/{scenario.name}-{_utc_stamp()}.mcap")
    if record is not None:
        record.parent.mkdir(parents=True, exist_ok=True)
    logs_dir = Path(args.service_logs) if args.service_logs else (
        (record.parent if record else Path("logs")) / f"{(record.stem if record else scenario.name + '-' + _utc_stamp())}.services")

    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    env = dict(os.environ, WOLFNAV_CONNECT=endpoint, WOLFNAV_LISTEN="tcp/127.0.0.1:0", PYTHONUNBUFFERED="1")
    env.pop("WOLFNAV_ZENOH_CONFIG", None)
    env.pop("WOLFNAV_MODE", None)
    if args.namespace:
        env["WOLFNAV_NAMESPACE"] = args.namespace
    else:
        env.pop("WOLFNAV_NAMESPACE", None)

    node = Node("launcher", BusOptions(listen=[endpoint], mode="router", namespace=args.namespace), default_mode="router")
    stopping = {"signal": False}

    def on_signal(signum: int) -> None:
        stopping["signal"] = True
        node.stop.set()

    on_stop_signals(on_signal)

    monitor = RunMonitor(goal=scenario.robot.goal, goal_tolerance_m=scenario.robot.goal_tolerance_m,
                         timeout_s=args.timeout, stop_on_collision=not args.continue_on_collision)
    for key in ("sim/status", "odom", "planner/status", "controller/status"):
        node.subscribe(key)
    rosout = node.publisher("rosout")
    goal_pub = node.publisher("goal_pose")

    services = _services(args, scenario, scenario_ref, record, logs_dir, env)
    progress = _Progress(args.quiet)
    exit_code = 1
    try:
        before_sim = [s for s in services if s.name != "sim"]
        for s in before_sim:
            s.start()
        missing = _wait_alive(node, before_sim, STARTUP_TIMEOUT_S)
        if missing:
            return _startup_failure(missing, services, node)
        gx, gy = scenario.robot.goal
        goal_pub.put(m.pose_stamped(0.0, gx, gy, 0.0))
        sim = services[-1]
        sim.start()
        _write_state(logs_dir, endpoint, services)
        missing = _wait_alive(node, [sim], STARTUP_TIMEOUT_S)
        if missing:
            return _startup_failure(missing, services, node)
        log.info("all services up on %s; driving %s with %s + %s at rate %g", endpoint, scenario.name,
                 args.planner, args.controller, args.rate)

        last_status_wall = pending_wall = time.monotonic()
        while not node.stop.is_set() and not monitor.outcome.done:
            ev = node.next_event(0.1)
            if ev is not None:
                with node.guard(ev.key):
                    monitor.handle(ev.key, ev.msg)
                if ev.key == "sim/status":
                    last_status_wall = time.monotonic()
            progress.show(monitor.progress_line())
            now = time.monotonic()
            if not monitor.pending:
                pending_wall = now
            elif now - pending_wall > SETTLE_WAIT_S:  # the odom of the deciding stamp never came
                monitor.settle()
            if now - last_status_wall > STALL_TIMEOUT_S:
                monitor.finish(False, f"no sim/status for {STALL_TIMEOUT_S:g} s of wall time")
            for s in services:
                if _supervise(s, now, record, rosout, monitor, log):
                    _write_state(logs_dir, endpoint, services)
        progress.show(monitor.progress_line(), force=True)
        progress.end()
        if stopping["signal"] and not monitor.outcome.done:
            monitor.finish(False, "interrupted")
        exit_code = 0 if monitor.outcome.reached else 1
    finally:
        # The recorder goes last, so that it gets everything the others said up to their end.
        stop_all([s for s in services if s.name != "recorder"])
        stop_all([s for s in services if s.name == "recorder"])
        node.close()

    summary = monitor.summary(str(record) if record else None)
    summary.update(scenario=scenario.name, planner=args.planner, controller=args.controller, seed=args.seed,
                   rate=args.rate, restarts={s.name: s.restarts for s in services if s.restarts})
    _print_summary(summary, args.json)
    return exit_code


def _supervise(s: ServiceProcess, now: float, record, rosout, monitor: RunMonitor, log) -> bool:
    """Restart a dead service once its back-off has passed (True when it did); end the run when
    it cannot be restarted."""
    if s.pending_restart:
        if now >= s.next_start:
            s.pending_restart = False
            _restart(s, record, rosout, monitor, log)
            return True
        return False
    code = s.died()
    if code is None:
        return False
    text = f"{s.name} exited with status {code}"
    if s.schedule_restart(now):
        s.pending_restart = True
        log.warning("%s; restarting in %.1f s (try %d/%d)", text, s.next_start - now, s.restarts, s.max_restarts)
        rosout.put(m.log(monitor.t, "launcher", f"{text}; restarting (try {s.restarts}/{s.max_restarts})", 30))
    else:
        why = "not restartable" if not s.restartable else f"gave up after {s.max_restarts} restarts"
        monitor.finish(False, f"{text} ({why}); its output ends:\n{s.tail()}")
        s.proc = None
    return False


def _write_state(logs_dir: Path, endpoint: str, services: list[ServiceProcess]) -> None:
    """logs_dir/run.json: the bus endpoint and each service's pid, for tools and fault tests."""
    state = {"endpoint": endpoint, "pids": {s.name: s.proc.pid for s in services if s.proc is not None}}
    tmp = logs_dir / "run.json.tmp"
    tmp.write_text(json.dumps(state))
    tmp.replace(logs_dir / "run.json")


def _restart(s: ServiceProcess, record, rosout, monitor, log) -> None:
    if s.name == "recorder" and record is not None:
        # Never overwrite what the killed recorder left: the next part gets its own file.
        part = record.with_name(f"{record.stem}.part{s.restarts + 1}{record.suffix}")
        s.argv = ["recorder", "-o", str(part)] + s.argv[3:]
    s.start()
    log.info("restarted %s (try %d/%d)", s.name, s.restarts, s.max_restarts)
    rosout.put(m.log(monitor.t, "launcher", f"restarted {s.name} (try {s.restarts}/{s.max_restarts})", 20))


def _wait_alive(node: Node, services: list[ServiceProcess], timeout_s: float) -> list[ServiceProcess]:
    """Wait for every service's liveliness token; those that never came (or died) are returned."""
    alive: set[str] = set()

    def on_alive(name: str, up: bool) -> None:
        (alive.add if up else alive.discard)(name)

    node.watch_alive(on_alive)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not node.stop.is_set():
        if all(s.name in alive for s in services):
            return []
        if any(s.died() is not None for s in services):
            break
        time.sleep(0.02)
    return [s for s in services if s.name not in alive]


def _startup_failure(missing: list[ServiceProcess], services, node) -> int:
    for s in missing:
        code = s.died()
        state = f"exited with status {code}" if code is not None else "never came alive"
        print(f"wolfnav run: failed: {s.name} {state}; its output ends:\n{s.tail()}", file=sys.stderr)
    return 1


def _print_summary(summary: dict, as_json: bool) -> None:
    verdict = "reached the goal" if summary["reached"] else f"did not reach the goal ({summary['reason']})"
    clearance = summary["min_clearance_m"]
    print(f"{summary['scenario']}: {summary['planner']} + {summary['controller']} {verdict}")
    print(f"  time {summary['time_s']:.2f} s (sim)   path {summary['path_length_m']:.2f} m   "
          f"min clearance {clearance if clearance is None else f'{clearance:.3f}'} m   collisions {summary['collisions']}")
    if summary.get("restarts"):
        print(f"  restarts: {summary['restarts']}")
    print(f"  log: {summary['log'] or '(not recorded)'}")
    if as_json:
        print(json.dumps(summary))
