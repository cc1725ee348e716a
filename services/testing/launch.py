"""A process graph for one test: the launcher's own code, the test holding the router.

    with Launch("paper-s1", rate=0, nodes={"controller": [sys.executable, "my_controller.py"]}) as run:
        summary = run.wait_done()          # the launcher's referee: reached, collision, timeout, ...
    assert_reached(run.log_path, within_s=30)

What it does is what `wolfnav run` does (wolfnav.launcher.cli: the same graph file and ${...}
variables, the same start phases and the same referee), with what a test needs on top:
- its own router (this process's session, on a free loopback port) and its own folder (a fresh
  temporary one unless given) for the recording and each service's log, so that tests run side
  by side (pytest-xdist) without meeting;
- headless: no viz unless asked; lockstep (rate 0, the default) or any --rate;
- `nodes` changes the graph: a name of the graph given a command line replaces that node in
  place (a user's own controller), a new name adds one before the sim, None removes one. A
  foreign node must hold the liveliness token `wolfnav/alive/<its name>` (one zenoh call, see
  docs/testing.md), which is how the launch knows it is up before time starts;
- no restarts: a service that dies ends the run, with its log's last lines in the reason;
- teardown whatever happens: leaving the `with` (a failed assert, KeyboardInterrupt) stops every
  process group, the recorder last; each service also gets SIGTERM if this process dies
  (PR_SET_PDEATHSIG, the launcher's ServiceProcess), and an atexit hook stops launches still up.
"""
from __future__ import annotations

import argparse
import atexit
import queue
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from wolfnav.launcher import cli as launcher
from wolfnav.launcher.graph import NodeSpec, load_graph, resolve_graph
from wolfnav.netutil import free_port

_LIVE: set["Launch"] = set()  # started and not yet stopped, for the atexit hook


@atexit.register
def _stop_leftover_launches() -> None:
    for run in list(_LIVE):
        run.stop()


class LaunchError(RuntimeError):
    """A graph that could not be started: which services, and what their logs end with."""


@dataclass
class UserNode:
    """A node of the user's own: its whole command line (${scenario}, ${rate} ... are filled in as in
    a graph file, docs/graph.md) and the name of the liveliness token it holds (default: its name)."""
    argv: Sequence[str]
    ready_as: str = ""
    start: str = "before_goal"
    namespace: str | None = None  # default: the first robot's


class Launch:
    """One started graph; see the module docstring. Use it as a context manager, or start()/stop()."""

    def __init__(self, scenario: str = "paper-s1", *, graph: str | None = None, rate: float = 0.0,
                 nodes: dict[str, Sequence[str] | UserNode | None] | None = None, record: bool = True,
                 workdir: str | Path | None = None, timeout_s: float = 120.0, seed: int = 0,
                 run_options: Sequence[str] = (), subscribe: Sequence[str] = (),
                 startup_timeout_s: float = launcher.STARTUP_TIMEOUT_S):
        """run_options: more `wolfnav run` options (`--controller dwa`, `--viz`, ...), parsed by the
        launcher's own parser. timeout_s: sim seconds, as `--timeout`. subscribe: keys that `bus`
        keeps from before the first node starts (a lockstep run may be over before the test's
        next line)."""
        p = argparse.ArgumentParser(prog="wolfnav.testing.Launch")
        launcher.add_arguments(p)
        self.args = p.parse_args([scenario, "--rate", f"{rate:g}", "--timeout", f"{timeout_s:g}", "--seed", str(seed),
                                  *(() if record else ("--no-record",)), *run_options])
        self.graph_ref = graph
        self.overrides = dict(nodes or {})
        self.startup_timeout_s = startup_timeout_s
        self.subscribe = tuple(subscribe)
        self._own_dir = workdir is None
        self.workdir = Path(workdir) if workdir is not None else None
        self.endpoint = ""
        self.log_path: Path | None = None
        self.services: list = []
        self.robots: list[launcher.RefereedRobot] = []
        self.buses: dict = {}
        self.bus = None
        self._events: queue.Queue = queue.Queue(maxsize=100000)
        self._started = False

    # --- life cycle -----------------------------------------------------------------------------
    def start(self) -> "Launch":
        from wolfnav.testing.client import BusClient
        from wolfnav.world.scenario import load_scenario, resolve, robot_description

        args = self.args
        launcher.validate_args(args)
        cmd_vel_type = launcher.cmd_vel_type_of(args)
        graph = load_graph(resolve_graph(self.graph_ref))
        scenario = load_scenario(args.scenario)
        scenario_ref = str(resolve(args.scenario))
        if self.workdir is None:
            self.workdir = Path(tempfile.mkdtemp(prefix=f"wolfnav-test-{scenario.name}-"))
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.log_path = None if args.no_record else self.workdir / f"{scenario.name}.mcap"
        viz_file = self.workdir / f"{scenario.name}.rrd" if args.viz else None
        params_file = launcher.run_params(args, scenario_ref, self.workdir / "services")
        robot = robot_description(params_file, scenario)
        variables = launcher.graph_variables(args, scenario, scenario_ref, self.log_path, viz_file, robot)
        robot_specs, nodes = graph.instantiate(variables)
        nodes = _apply(nodes, self.overrides, variables, robot_specs[0].namespace, graph.source)

        _LIVE.add(self)
        self._started = True
        try:
            self._open_router(robot_specs, nodes)
            for r in robot_specs:
                sc = scenario if r.scenario == scenario_ref else load_scenario(r.scenario)
                self.robots.append(launcher.RefereedRobot(r, sc, launcher.referee(args, params_file, sc),
                                                          self.buses[r.namespace]))
            for i, r in enumerate(self.robots):
                for key in ("sim/status", "odom", "planner/status", "controller/status"):
                    r.bus.subscribe(key, lambda ev, i=i: self._events.put_nowait((i, ev)))
            goal_pubs = [r.bus.publisher("goal_pose") for r in self.robots]
            self.bus = BusClient(node=self.robots[0].bus)
            self.bus._pubs["goal_pose"] = goal_pubs[0]  # a test's new goal replaces the run's, on one cache
            self.bus.subscribe(*self.subscribe)
            self.services = launcher.make_services(nodes, self.workdir / "services", launcher.service_env(self.endpoint, "", cmd_vel_type, params_file))
            missing = launcher.start_graph(
                self.services, self.buses, lambda: launcher.publish_goals(self.robots, goal_pubs),
                self.startup_timeout_s,
                on_started=lambda: launcher.write_state(self.workdir / "services", self.endpoint, self.services))
            if missing:
                raise LaunchError("; ".join(_why_missing(s) for s in missing))
            now = time.monotonic()
            for r in self.robots:
                r.last_status_wall = r.pending_wall = now
        except BaseException:
            self.stop()
            raise
        return self

    def _open_router(self, robot_specs, nodes: list[NodeSpec]) -> None:
        """The router session on a free port; another test may take the port between the look and the
        bind, so a few tries."""
        for attempt in range(5):
            self.endpoint = f"tcp/127.0.0.1:{free_port()}"
            try:
                for ns in [r.namespace for r in robot_specs] + [n.namespace for n in nodes]:
                    launcher.open_bus(self.buses, ns, self.endpoint, service="test", strict=False)
                return
            except Exception:  # zenoh's error for a listen that failed
                self._close_buses()
                if attempt == 4:
                    raise

    def stop(self) -> dict[str, str]:
        """Every service stopped (SIGINT, then SIGTERM after 10 s, SIGKILL after 3 s more), the
        recorder last; the sessions closed. Returns recording path -> why it is unfinished (its
        recorder needed more than SIGINT, or exited non-zero), {} when every file is whole."""
        if not self._started:
            return {}
        self._started = False
        try:
            return launcher.unfinished_recordings(self.services, launcher.stop_graph(self.services))
        finally:
            self._close_buses()
            _LIVE.discard(self)

    def _close_buses(self) -> None:
        for b in reversed(list(self.buses.values())):
            b.close()
        self.buses.clear()

    def cleanup(self) -> None:
        """Remove the temporary folder the launch made itself (not a given workdir)."""
        if self._own_dir and self.workdir is not None:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def __enter__(self) -> "Launch":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # --- the run --------------------------------------------------------------------------------
    def wait_done(self, timeout_s: float = 300.0) -> dict:
        """Referee the run as `wolfnav run` does until it ends (goal, contact, sim timeout, stall,
        a dead service); the summary (`run --json`'s keys). TimeoutError after timeout_s of wall time."""
        deadline = time.monotonic() + timeout_s
        monitors = [r.monitor for r in self.robots]
        while not all(mo.outcome.done for mo in monitors):
            now = time.monotonic()
            if now > deadline:
                raise TimeoutError(f"the run did not end within {timeout_s:g} s of wall time: "
                                   + " | ".join(mo.progress_line() for mo in monitors))
            try:
                i, ev = self._events.get(timeout=0.1)
                self.robots[i].handle(ev)
            except queue.Empty:
                pass
            for r in self.robots:
                r.check(now)
            for s in self.services:
                code = s.died()
                if code is not None:
                    for mo in monitors:
                        mo.finish(False, f"{s.name} exited with status {code}; its output ends:\n{s.tail()}")
        recordings = {s.spec.namespace: s.spec.output for s in self.services if s.spec.command == "recorder"}
        return launcher.summarize(self.robots, recordings)

    @property
    def pids(self) -> dict[str, int]:
        return {s.name: s.proc.pid for s in self.services if s.proc is not None}

    def service_log(self, name: str) -> str:
        """What service `name` wrote (its stdout and stderr)."""
        s = next(s for s in self.services if s.name == name)
        return s.log_path.read_text(errors="replace") if s.log_path.exists() else ""

    def recording(self):
        """The run's recording, read (wolfnav.logs.reader.Log); complete once the launch has stopped."""
        from wolfnav.logs.reader import read_log
        if self.log_path is None:
            raise ValueError("this launch records nothing (record=False)")
        return read_log(self.log_path)


def _apply(nodes: list[NodeSpec], overrides: dict, variables: dict, namespace: str, source: str) -> list[NodeSpec]:
    """The graph's nodes with the test's replacements, additions and removals."""
    out = list(nodes)
    names = [n.name for n in out]
    for name, given in overrides.items():
        if given is None:
            if name not in names:
                raise KeyError(f"no node {name!r} to remove in the graph (it has {', '.join(names)})")
            out = [n for n in out if n.name != name]
            continue
        user = given if isinstance(given, UserNode) else UserNode(list(given))
        if not user.argv:
            raise ValueError(f"node {name!r}: an empty command line")
        old = next((n for n in out if n.name == name), None)
        spec = NodeSpec(name=name, command=str(user.argv[0]), args=[str(a) for a in user.argv[1:]],
                        namespace=(user.namespace if user.namespace is not None
                                   else old.namespace if old else namespace),
                        start=user.start, ready_as=user.ready_as or name, restart="never",
                        variables=dict(variables, output=""), source=f"{source} (+ the test's node {name!r})",
                        foreign=True)
        spec.argv()  # an unknown ${...} fails here, before anything starts
        if old is not None:
            out[out.index(old)] = spec
        else:  # before the first after_goal node (the sim), so it is up when time starts
            at = next((i for i, n in enumerate(out) if n.start == "after_goal"), len(out))
            out.insert(at, spec)
    return out


def _why_missing(s) -> str:
    code = s.died()
    state = f"exited with status {code}" if code is not None else "never showed its liveliness token"
    return f"{s.name} {state}; its output ends:\n{s.tail()}"
