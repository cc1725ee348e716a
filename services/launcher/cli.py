"""`wolfnav run [SCENARIO]`: every service of a process graph (launcher/graphs/default.toml unless
`--graph FILE`) as its own OS process, the robot driven to the goal, everyone stopped, a summary
printed (docs/interfaces.md §2).

The launcher's own session is the router (on a free loopback port) that all services connect to;
peers then link directly by gossip. It starts the recorder, map server, planner, controller (and
viz) first (the graph's order), waits for their liveliness tokens, publishes the goal, and only then starts the sim,
so time starts with everyone listening. (The sim's process starts with the others, imports and builds its world,
and is held before its session opens until then: wolfnav.bus.service's start gate.) It supervises: a service that dies is restarted with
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
import queue
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from wolfnav.schemas import messages as m
from wolfnav.bus.stopsignal import on_stop_signals
from wolfnav.bus import BusOptions, Node
from wolfnav.bus.config import add_ros_discovery_argument
from wolfnav.bus.service import setup_logging
from wolfnav.controller.variants import add_variant_arguments, variant_flags
from wolfnav import params
from wolfnav.errors import InputError
from wolfnav.launcher.graph import NodeSpec, RobotSpec, load_graph, resolve_graph
from wolfnav.launcher.monitor import STALL_WALL_S, RunMonitor
from wolfnav.launcher.supervisor import ServiceProcess, stop_all
from wolfnav.netutil import free_port
from wolfnav.topics import CMD_VEL_TYPES

STARTUP_TIMEOUT_S = 60.0  # wall seconds for every service to show its liveliness token
STALL_TIMEOUT_S = 30.0  # wall seconds without sim/status before the run counts as stalled
SETTLE_WAIT_S = 2.0  # wall seconds a run-ending sim/status waits for the odom of its stamp


def add_arguments(p: argparse.ArgumentParser) -> None:
    from wolfnav.planner.names import PLANNERS  # the one list, shared with `wolfnav plan` and the planner
    p.add_argument("scenario", nargs="?", default="paper-s2", metavar="SCENARIO",
                   help="scenario file or packaged name (default paper-s2; `wolfnav scenarios` lists them)")
    p.add_argument("--graph", metavar="FILE",
                   help="process graph (TOML launch file) or packaged name: default, two-robots (default: default)")
    p.add_argument("--planner", choices=sorted(PLANNERS), default="gsgwo", help="global planner (default gsgwo, the paper's way, handing to gsgwo-guided what it finds no room for)")
    p.add_argument("--controller", choices=["idwa", "dwa"], default="idwa", help="local controller (default idwa)")
    p.add_argument("--seed", type=int, default=0, help="seed for the planner and the lidar noise (default 0)")
    p.add_argument("--rate", type=float, default=1.0,
                   help="sim speed against the wall clock: 1 real time (default), 0 lockstep (deterministic)")
    p.add_argument("--timeout", type=float, default=120.0, metavar="S", help="sim seconds before giving up (default 120)")
    p.add_argument("--stall-s", type=float, default=STALL_WALL_S, metavar="S",
                   help="end the run as stalled when sim time makes no progress (or lockstep ticks go "
                        f"unanswered) for S wall seconds (default {STALL_WALL_S:g})")
    p.add_argument("--record", metavar="PATH", help="MCAP path (default logs/<scenario>-<UTC time>.mcap)")
    p.add_argument("--no-record", action="store_true", help="do not record")
    p.add_argument("--viz", action="store_true", help="start the Rerun viz service too")
    p.add_argument("--json", action="store_true",
                   help="print the summary as one JSON object, alone on stdout (the human summary goes to stderr)")
    p.add_argument("--continue-on-collision", action="store_true", help="a collision does not end the run")
    add_variant_arguments(p)
    p.add_argument("--namespace", default="", metavar="NS", help="key prefix for every service")
    p.add_argument("--cmd-vel-type", choices=list(CMD_VEL_TYPES), metavar="TYPE",
                   help="what cmd_vel carries, for every service that publishes, takes or records it: "
                        "twist_stamped (default $WOLFNAV_CMD_VEL_TYPE, else twist_stamped, as Nav2 on Jazzy) "
                        "or twist (a plain Twist, as many bases)")
    p.add_argument("--zenoh-config", metavar="FILE",
                   help="zenoh JSON5 config (TLS, access control) for the launcher's router and every service "
                        "(default $WOLFNAV_ZENOH_CONFIG); the services then connect as clients to the router")
    add_ros_discovery_argument(p)
    params.add_params_argument(p)
    p.add_argument("--service-logs", metavar="DIR", help="where each service's output goes (default beside the log)")
    p.add_argument("--quiet", action="store_true", help="no progress line")


def _utc_stamp() -> str:
    return dt.datetime.now(dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")


def validate_args(args) -> None:
    if not (args.rate >= 0 and math.isfinite(args.rate)):
        raise InputError(f"must be a finite number >= 0, not {args.rate}", field="--rate")
    if not (args.timeout > 0 and math.isfinite(args.timeout)):
        raise InputError(f"must be a positive number of sim seconds, not {args.timeout}", field="--timeout")
    if not (args.stall_s > 0 and math.isfinite(args.stall_s)):
        raise InputError(f"must be a positive number of wall seconds, not {args.stall_s}", field="--stall-s")
    if args.record and args.no_record:
        raise InputError("--record and --no-record exclude each other", field="--record")


def graph_variables(args, scenario, scenario_ref: str, record: Path | None, viz_file: Path | None,
                    robot=None) -> dict:
    """The ${...} values a graph file is filled with, from `wolfnav run`'s options (docs/graph.md);
    `robot` (a RobotDescription: the parameters file's over the scenario's) gives the robot's values."""
    robot = robot or scenario.robot
    return {
        "scenario": scenario_ref, "scenario_name": scenario.name,
        "planner": args.planner, "controller": args.controller,
        "seed": str(args.seed), "rate": f"{args.rate:g}",
        "lockstep": ["--lockstep"] if args.rate == 0 else [],
        "controller_variants": variant_flags(args),
        "record": str(record) if record is not None else "",
        "record_base": str(Path(record).with_suffix("")) if record is not None else "",
        "viz": "1" if args.viz else "",
        "viz_output": ["-o", str(viz_file)] if viz_file is not None else [],
        "robot_radius_m": f"{robot.radius_m:g}",
        "goal_tolerance_m": f"{robot.goal_tolerance_m:g}",
        "namespace": args.namespace.strip("/"),
        "sim_flags": sim_flags(args, record),
    }


def sim_flags(args, record: Path | None) -> list[str]:
    """The sim's run-wide flags: in lockstep, time holds while the recorder (when recording) or the
    controller is being restarted, so a restart loses no sim time from the log and the robot does
    not drive on without its controller."""
    flags = ["--continue-on-collision"] if args.continue_on_collision else []
    if args.rate == 0:
        flags += ["--hold-for", "recorder,controller" if record is not None else "controller"]
    return flags


def ros_discovery_of(args) -> BusOptions:
    """The run's --ros-discovery (else $WOLFNAV_ROS_DISCOVERY, else bridge) and ROS domain, as the
    BusOptions fields ros_discovery and ros_domain_id; InputError when unknown."""
    return BusOptions.from_args(argparse.Namespace(ros_discovery=getattr(args, "ros_discovery", None)))


def cmd_vel_type_of(args) -> str:
    """--cmd-vel-type, else $WOLFNAV_CMD_VEL_TYPE, else twist_stamped; InputError when unknown."""
    cmd_vel_type = args.cmd_vel_type or os.environ.get("WOLFNAV_CMD_VEL_TYPE") or "twist_stamped"
    BusOptions(cmd_vel_type=cmd_vel_type).validate()
    return cmd_vel_type


def run_params(args, scenario_ref: str, folder: Path) -> Path | None:
    """The run's parameters file (effective_params), checked first: a bad one fails here, before
    anything starts."""
    from wolfnav.params_cli import resolve as resolve_params

    resolve_params(params.params_path(args), scenario_ref)
    return effective_params(args, folder)


def referee(args, params_file: Path | None, scenario) -> RunMonitor:
    """The referee of one robot driving `scenario`, with the run's options."""
    from wolfnav.world.scenario import robot_description

    tolerance_m = robot_description(params_file, scenario).goal_tolerance_m
    return RunMonitor(goal=scenario.robot.goal, goal_tolerance_m=tolerance_m, timeout_s=args.timeout,
                      stop_on_collision=not args.continue_on_collision, stall_wall_s=args.stall_s)


def effective_params(args, folder: Path) -> Path | None:
    """The parameters file every service of the run reads ($WOLFNAV_PARAMS): the given one, with
    the run's options that are parameters (the controller's ablation switches) written in, so
    that the recorder's copy of the resolved parameters says what ran. None: neither was given."""
    from ruamel.yaml import YAML

    path = params.params_path(args)
    given = params.read_file(path) if path else {}
    switches = {name: value for name, value, on in (
        ("adaptive_speed", False, args.no_adaptive_speed), ("path_offset", False, args.no_path_offset),
        ("predict_motion", args.predict_motion, args.predict_motion is not None)) if on}
    if not path and not switches:
        return None
    if switches:
        given["controller"] = {**given.get("controller", {}), **switches}
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / "params.yaml"
    with out.open("w", encoding="utf-8") as f:
        yaml = YAML(typ="safe", pure=True)
        yaml.default_flow_style = False
        yaml.dump({name: {params.ROS_PARAMETERS: v} for name, v in given.items()}, f)
    return out.resolve()


def make_services(nodes: list[NodeSpec], logs_dir: Path, env: dict) -> list[ServiceProcess]:
    """One ServiceProcess per node, not started, each with its namespace and its log file."""
    out = []
    for spec in nodes:
        node_env = dict(env)
        if spec.namespace:
            node_env["WOLFNAV_NAMESPACE"] = spec.namespace
        else:
            node_env.pop("WOLFNAV_NAMESPACE", None)
        out.append(ServiceProcess(spec.name, spec.argv(), node_env, logs_dir / f"{spec.name}.log",
                                  restartable=spec.restart != "never", max_restarts=spec.max_restarts,
                                  backoff_s=spec.backoff_s, spec=spec, foreign=spec.foreign))
    return out


def service_env(endpoint: str, zenoh_config: str, cmd_vel_type: str = "twist_stamped",
                params_file: Path | None = None, ros: BusOptions | None = None) -> dict:
    """The environment every service of a run starts with: connected to the run's router, in the
    run's one discovery mode (`ros`, from ros_discovery_of)."""
    # Bus options reach every node through WOLFNAV_* variables, whatever its graph's args say:
    # --cmd-vel-type too, so that every service that publishes, takes or records cmd_vel agrees.
    env = dict(os.environ, WOLFNAV_CONNECT=endpoint, WOLFNAV_LISTEN="tcp/127.0.0.1:0", PYTHONUNBUFFERED="1",
               WOLFNAV_CMD_VEL_TYPE=cmd_vel_type)
    env.pop("WOLFNAV_ZENOH_CONFIG", None)
    env.pop(params.ENV, None)
    if params_file is not None:
        env[params.ENV] = str(params_file)
    env.pop("WOLFNAV_MODE", None)
    if ros is not None:
        env["WOLFNAV_ROS_DISCOVERY"] = ros.ros_discovery
    if zenoh_config:
        # Every link goes through the launcher's router, where the file's TLS and access control
        # hold: clients open no listening port of their own that a peer could reach around it.
        env.update(WOLFNAV_ZENOH_CONFIG=str(Path(zenoh_config).resolve()), WOLFNAV_MODE="client")
        env.pop("WOLFNAV_LISTEN")
    return env


def open_bus(buses: dict[str, Node], ns: str, endpoint: str, zenoh_config: str = "", named_in_config: bool = False,
             service: str = "launcher", strict: bool = True, ros: BusOptions | None = None) -> Node:
    """The run's session in namespace `ns`, opened once: the first one is the router everyone
    connects to, the others are clients of it; all in the run's discovery mode (`ros`)."""
    mode = {} if ros is None else {"ros_discovery": ros.ros_discovery, "ros_domain_id": ros.ros_domain_id}
    if ns not in buses:
        if not buses:
            opts = BusOptions(listen=[] if named_in_config else [endpoint], mode="router", namespace=ns,
                              zenoh_config=zenoh_config, **mode)
            buses[ns] = Node(service, opts, default_mode="router", strict=strict)
        else:
            opts = BusOptions(connect=[endpoint], mode="client", namespace=ns, zenoh_config=zenoh_config, **mode)
            buses[ns] = Node(service, opts, default_mode="client", token=False, strict=strict)
    return buses[ns]


def start_graph(services: list[ServiceProcess], buses: dict[str, Node], publish_goals, timeout_s: float,
                on_started=lambda: None) -> list[ServiceProcess]:
    """The graph's two phases: the before_goal nodes, their liveliness tokens awaited, the goals
    published, then the after_goal nodes (the sim), so that time starts with everyone listening. The
    after_goal processes start with the others and are held before their session opens
    (wolfnav.bus.service's start gate), so their imports do not wait. Those that never came alive (or died): [] when everyone is up."""
    before_sim = [s for s in services if s.spec.start == "before_goal"]
    after_goal = [s for s in services if s.spec.start == "after_goal"]
    for s in before_sim:
        s.start()
    for s in after_goal:
        s.prestart()  # imports and builds its world meanwhile; its session opens at start()
    missing = wait_alive(buses, before_sim, timeout_s)
    if missing:
        return missing
    publish_goals()
    for s in after_goal:
        s.start()
    on_started()
    return wait_alive(buses, after_goal, timeout_s)


# A recorder stopped writes out what it still holds and waits for what is on its way (at most its
# drain_max_s, 5 s); on a loaded machine that takes longer, and SIGTERM/SIGKILL would cut it short.
LAST_STOP_TIMEOUT_S = 30.0


def stop_graph(services: list[ServiceProcess]) -> dict[str, str]:
    """Everyone stopped; the recorder (stop = "last") after the others, so it gets all they said.
    Returns those that did not stop cleanly, and how (supervisor.stop_all)."""
    unclean = stop_all([s for s in services if s.spec.stop != "last"])
    return unclean | stop_all([s for s in services if s.spec.stop == "last"], timeout_s=LAST_STOP_TIMEOUT_S)


def unfinished_recordings(services: list[ServiceProcess], unclean: dict[str, str]) -> dict[str, str]:
    """Recording path -> why it is not a finished file: its recorder did not stop cleanly (it
    was killed, so the file has no summary and no index, or it exited non-zero: its counts differ)."""
    return {current_output(s): f"its recorder ({s.name}) ended with {unclean[s.name]} when stopped"
            for s in services if s.spec.command == "recorder" and s.name in unclean and s.spec.output}


def current_output(s: ServiceProcess) -> str:
    """Where a writer's running process writes: its output, or after restarts the latest part (_restart)."""
    return next_part(s.spec.output, s.restarts) if s.restarts else s.spec.output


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


@dataclass
class RefereedRobot:
    """One refereed robot: its bus (the launcher's session in its namespace) and its monitor."""
    spec: RobotSpec
    scenario: object
    monitor: RunMonitor
    bus: Node
    last_status_wall: float = 0.0
    pending_wall: float = 0.0  # since when its monitor waits for the odom of a deciding stamp

    def handle(self, ev) -> None:
        with self.bus.guard(ev.key):
            self.monitor.handle(ev.key, ev.msg)
        if ev.key == "sim/status":
            self.last_status_wall = time.monotonic()

    def check(self, now: float) -> None:
        """The wall-clock rules of a run: a deciding stamp's odom waited for at most SETTLE_WAIT_S,
        sim time that stalls, a sim/status that stops coming."""
        if not self.monitor.pending:
            self.pending_wall = now
        elif now - self.pending_wall > SETTLE_WAIT_S:  # the odom of the deciding stamp never came
            self.monitor.settle()
        self.monitor.check_stall(now)
        if not self.monitor.outcome.done and now - self.last_status_wall > STALL_TIMEOUT_S:
            self.monitor.finish(False, f"no sim/status for {STALL_TIMEOUT_S:g} s of wall time")


def _bus_endpoint(zenoh_config: str) -> tuple[str, bool]:
    """The launcher router's endpoint, and whether the zenoh config file names it (listen/endpoints
    for the router); without one, a free loopback TCP port."""
    if zenoh_config:
        conf = BusOptions(zenoh_config=zenoh_config).zenoh_config_object("router")
        try:
            listen = json.loads(conf.get_json("listen/endpoints"))
        except Exception:
            listen = []
        if isinstance(listen, dict):  # mode-dependent: {router: [...], peer: [...], client: [...]}
            listen = listen.get("router", [])
        if listen:
            # The services connect where the router listens; a wildcard host is reached on loopback.
            return listen[0].replace("0.0.0.0", "127.0.0.1").replace("[::]", "[::1]"), True
    return f"tcp/127.0.0.1:{free_port()}", False


def main(args: argparse.Namespace) -> int:
    from wolfnav.world.scenario import load_scenario, resolve, robot_description

    validate_args(args)
    graph = load_graph(resolve_graph(args.graph))  # InputError -> exit 2 before anything starts
    scenario = load_scenario(args.scenario)
    scenario_ref = str(resolve(args.scenario))
    zenoh_config = args.zenoh_config or os.environ.get("WOLFNAV_ZENOH_CONFIG", "")
    if zenoh_config:
        BusOptions(zenoh_config=zenoh_config).validate()
    # One discovery mode for the whole graph: the launcher's own sessions and every service's.
    ros = ros_discovery_of(args)
    cmd_vel_type = cmd_vel_type_of(args)
    log = setup_logging("launcher")
    logging.getLogger("wolfnav.bus").setLevel(logging.ERROR)

    record = None if args.no_record else Path(args.record or f"logs/{scenario.name}-{_utc_stamp()}.mcap")
    if record is not None:
        record.parent.mkdir(parents=True, exist_ok=True)
    logs_dir = Path(args.service_logs) if args.service_logs else (
        (record.parent if record else Path("logs")) / f"{(record.stem if record else scenario.name + '-' + _utc_stamp())}.services")
    viz_file = None
    if args.viz and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        # Headless: keep the live view as a file beside the log instead of a viewer window.
        viz_file = (record or logs_dir / scenario.name).with_suffix(".rrd")
    params_file = run_params(args, scenario_ref, logs_dir)
    robot = robot_description(params_file, scenario)
    robot_specs, nodes = graph.instantiate(graph_variables(args, scenario, scenario_ref, record, viz_file, robot))

    endpoint, named_in_config = _bus_endpoint(zenoh_config)
    env = service_env(endpoint, zenoh_config, cmd_vel_type, params_file, ros)

    stopping = {"signal": False}
    events: queue.Queue = queue.Queue(maxsize=10000)
    robots: list[RefereedRobot] = []
    buses: dict[str, Node] = {}

    def bus(ns: str) -> Node:
        return open_bus(buses, ns, endpoint, zenoh_config, named_in_config, ros=ros)

    def on_signal(signum: int) -> None:
        stopping["signal"] = True
        for b in buses.values():
            b.stop.set()

    for i, r in enumerate(robot_specs):
        sc = scenario if r.scenario == scenario_ref else load_scenario(r.scenario)
        robots.append(RefereedRobot(r, sc, referee(args, params_file, sc), bus(r.namespace)))
    for s in nodes:
        bus(s.namespace)
    node = robots[0].bus
    on_stop_signals(on_signal)

    def enqueue(i: int):
        def put(ev) -> None:
            try:
                events.put_nowait((i, ev))
            except queue.Full:  # the referee fell behind: losing progress samples beats blocking zenoh
                pass
        return put

    for i, r in enumerate(robots):
        for key in ("sim/status", "odom", "planner/status", "controller/status"):
            r.bus.subscribe(key, enqueue(i))
    rosout = {ns: b.publisher("rosout") for ns, b in buses.items()}
    goal_pubs = [r.bus.publisher("goal_pose") for r in robots]

    services = make_services(nodes, logs_dir, env)
    progress = _Progress(args.quiet)
    exit_code = 1
    monitors = [r.monitor for r in robots]
    try:
        missing = start_graph(services, buses, lambda: publish_goals(robots, goal_pubs), STARTUP_TIMEOUT_S,
                              on_started=lambda: write_state(logs_dir, endpoint, services))
        if missing:
            return _startup_failure(missing, services, node)
        log.info("all services up on %s; driving %s with %s + %s at rate %g (graph %s)", endpoint, scenario.name,
                 args.planner, args.controller, args.rate, graph.name)

        for r in robots:
            r.last_status_wall = r.pending_wall = time.monotonic()
        while not node.stop.is_set() and not all(mo.outcome.done for mo in monitors):
            try:
                i, ev = events.get(timeout=0.1)
            except queue.Empty:
                ev = None
            if ev is not None:
                robots[i].handle(ev)
            progress.show("  |  ".join(mo.progress_line() for mo in monitors))
            now = time.monotonic()
            for r in robots:
                r.check(now)
            for s in services:
                if _supervise(s, now, rosout[s.spec.namespace], monitors, log):
                    write_state(logs_dir, endpoint, services)
        progress.show("  |  ".join(mo.progress_line() for mo in monitors), force=True)
        progress.end()
        for mo in monitors:
            if stopping["signal"] and not mo.outcome.done:
                mo.finish(False, "interrupted")
        exit_code = 0 if all(mo.outcome.reached for mo in monitors) else 1
    finally:
        unfinished = unfinished_recordings(services, stop_graph(services))
        for b in reversed(list(buses.values())):
            b.close()

    summary = summarize(robots, {s.spec.namespace: s.spec.output for s in services if s.spec.command == "recorder"})
    if unfinished:
        # a run whose recording is broken did not do its whole job, however it drove
        for path, why in unfinished.items():
            log.error("the recording %s is not finished: %s (`wolfnav report` recovers what reached the disk)",
                      path, why)
        summary["unfinished_recordings"] = unfinished
        exit_code = 1
    summary.update(scenario=scenario.name, planner=args.planner, controller=args.controller, seed=args.seed,
                   rate=args.rate, restarts={s.name: s.restarts for s in services if s.restarts})
    if viz_file is not None:
        summary["viz"] = str(viz_file)
    _print_summary(summary, args.json)
    return exit_code


def publish_goals(robots: list[RefereedRobot], goal_pubs) -> None:
    """Each robot's goal from its scenario, on its latched goal_pose."""
    for r, pub in zip(robots, goal_pubs):
        gx, gy = r.scenario.robot.goal
        pub.put(m.pose_stamped(0.0, gx, gy, 0.0))


def summarize(robots: list[RefereedRobot], recordings: dict[str, str]) -> dict:
    """One robot: its monitor's summary (the keys of docs/interfaces.md §2). Several: the same keys over all of them
    (reached only if every one did; log: the first robot's) and each robot's own under `robots`,
    by namespace. A robot's log is what the recorder in its namespace writes."""
    def log(r):
        return recordings.get(r.spec.namespace) or None
    if len(robots) == 1:
        return robots[0].monitor.summary(log(robots[0]))
    each = {r.spec.namespace or f"robot{i}": r.monitor.summary(log(r)) for i, r in enumerate(robots)}
    clear = [s["min_clearance_m"] for s in each.values() if s["min_clearance_m"] is not None]
    return {
        "reached": all(s["reached"] for s in each.values()),
        "collisions": sum(s["collisions"] for s in each.values()),
        "time_s": max(s["time_s"] for s in each.values()),
        "path_length_m": round(sum(s["path_length_m"] for s in each.values()), 3),
        "min_clearance_m": min(clear) if clear else None,
        "log": log(robots[0]),
        "reason": "; ".join(f"{ns}: {s['reason']}" for ns, s in each.items()),
        "robots": each,
    }


def _supervise(s: ServiceProcess, now: float, rosout, monitors: list[RunMonitor], log) -> bool:
    """Restart a dead service once its back-off has passed (True when it did); end the run when
    it cannot be restarted."""
    t = max(mo.t for mo in monitors)
    if s.pending_restart:
        if now >= s.next_start:
            s.pending_restart = False
            _restart(s, rosout, t, log)
            return True
        return False
    code = s.died()
    if code is None:
        return False
    text = f"{s.name} exited with status {code}"
    if s.schedule_restart(now):
        s.pending_restart = True
        log.warning("%s; restarting in %.1f s (try %d/%d)", text, s.next_start - now, s.restarts, s.max_restarts)
        rosout.put(m.log(t, "launcher", f"{text}; restarting (try {s.restarts}/{s.max_restarts})", 30))
    else:
        why = "not restartable" if not s.restartable else f"gave up after {s.max_restarts} restarts"
        for mo in monitors:
            mo.finish(False, f"{text} ({why}); its output ends:\n{s.tail()}")
        s.proc = None
    return False


def write_state(logs_dir: Path, endpoint: str, services: list[ServiceProcess]) -> None:
    """logs_dir/run.json: the bus endpoint and each service's pid, for tools and fault tests."""
    state = {"endpoint": endpoint, "pids": {s.name: s.proc.pid for s in services if s.proc is not None}}
    tmp = logs_dir / "run.json.tmp"
    tmp.write_text(json.dumps(state))
    tmp.replace(logs_dir / "run.json")


def next_part(output: str, restarts: int) -> str:
    """Where a restarted writer puts its part: never over what the killed one left."""
    p = Path(output)
    return str(p.with_name(f"{p.stem}.part{restarts + 1}{p.suffix}"))


def _restart(s: ServiceProcess, rosout, t: float, log) -> None:
    if s.spec.output:
        s.argv = s.spec.argv(output=current_output(s))
    s.start()
    log.info("restarted %s (try %d/%d)", s.name, s.restarts, s.max_restarts)
    rosout.put(m.log(t, "launcher", f"restarted {s.name} (try {s.restarts}/{s.max_restarts})", 20))


def wait_alive(buses: dict[str, Node], services: list[ServiceProcess], timeout_s: float) -> list[ServiceProcess]:
    """Wait for every service's liveliness token (wolfnav/alive/<service> in its namespace); those
    that never came (or died) are returned."""
    alive: set[tuple[str, str]] = set()
    for ns, b in buses.items():
        def on_alive(name: str, up: bool, ns=ns) -> None:
            (alive.add if up else alive.discard)((ns, name))
        b.watch_alive(on_alive)

    def token(s: ServiceProcess) -> tuple[str, str]:
        return s.spec.namespace, s.spec.ready_as

    stop = next(iter(buses.values())).stop
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not stop.is_set():
        if all(token(s) in alive for s in services):
            return []
        if any(s.died() is not None for s in services):
            break
        time.sleep(0.02)
    return [s for s in services if token(s) not in alive]


def _startup_failure(missing: list[ServiceProcess], services, node) -> int:
    for s in missing:
        code = s.died()
        state = f"exited with status {code}" if code is not None else "never came alive"
        print(f"wolfnav run: failed: {s.name} {state}; its output ends:\n{s.tail()}", file=sys.stderr)
    return 1


def _print_summary(summary: dict, as_json: bool) -> None:
    """The human summary; with --json it goes to stderr and the JSON object stands alone on stdout."""
    human = sys.stderr if as_json else sys.stdout
    verdict = "reached the goal" if summary["reached"] else f"did not reach the goal ({summary['reason']})"
    clearance = summary["min_clearance_m"]
    print(f"{summary['scenario']}: {summary['planner']} + {summary['controller']} {verdict}", file=human)
    print(f"  time {summary['time_s']:.2f} s (sim)   path {summary['path_length_m']:.2f} m   "
          f"min clearance {clearance if clearance is None else f'{clearance:.3f}'} m   collisions {summary['collisions']}",
          file=human)
    for ns, s in summary.get("robots", {}).items():
        print(f"  {ns}: {'reached' if s['reached'] else s['reason']}, time {s['time_s']:.2f} s, "
              f"path {s['path_length_m']:.2f} m, collisions {s['collisions']}", file=human)
    if summary.get("restarts"):
        print(f"  restarts: {summary['restarts']}", file=human)
    print(f"  log: {summary['log'] or '(not recorded)'}", file=human)
    if summary.get("viz"):
        print(f"  viz: {summary['viz']} (open with `rerun {summary['viz']}`)", file=human)
    if as_json:
        print(json.dumps(summary))
