"""`wolfnav bench chaos`: whole runs under random faults, and what the runtime did about each.

Each run is one `wolfnav run --json` (lockstep or real time, `--rate 0,1` alternates), started as a
child process. Once the launcher has written <run>.services/run.json (bus endpoint, service pids),
the bench joins the bus with a client of its own and injects the run's faults at sim times drawn
from the seed (`--seed`, run i uses seed + i), or given with `--plan`:

- `kill`: SIGKILL of a restartable service (recorder, mapserver, planner, controller; the sim is
  the world and is not restartable by design, so it is never killed);
- `stop`: SIGSTOP of any service, SIGCONT 0.5 to 3 s later;
- `flood`: 60 bad payloads on one random bus key (chaos_payloads.garbage: random bytes, truncated
  CDR, wrong types, huge lengths, NaN/inf, absurd sizes such as a map whose width × height does not
  match its data or a Path through a point 1e9 m away);
- `far_goal`: a goal_pose 1e3 to 1e9 m away; `bad_map`: a consistent map of another world;
- `fake_success`: a sim/status claiming goal_reached while the robot is elsewhere (the run's
  verdict must not trust one message).

Per run it reports: the outcome from the run's summary AND from ground truth (the sim's last odom
against the goal: the latest of the recording's and of what the bench heard live on the bus, the
bench's own publications left out in both; a recording that misses the end, after a recorder was
stopped or killed, is flagged with where it ends), so a run that claims success away from the goal
is a `wrong_success`; every death of a service and its cause: `kill`
(ours), `input` (it exited by itself with a traceback after an input fault: the finding this bench
exists for; the traceback's last line is kept), `crash` (a traceback, no input fault before),
`exit` (no traceback); the launcher's restarts; per kill whether the service came back (or that the run ended less
than RECOVERY_DUE_S after the kill, before a restart was due: not counted either way), the time
from the kill to its liveliness token and to the next cmd_vel, and for a recorder the messages in
the parts before and after and those the bus carried while no recorder was there (`lost`);
tracebacks that services logged and survived; per stop, the cmd_vel sent in the 0.3 s after
SIGCONT (a controller answering every scan queued while it was stopped sends a burst).

Output under --out (default logs/bench): chaos-<utc>.json (write_json), chaos-<utc>.txt (the
tables), the runs' recordings and service logs in chaos-<utc>/. Exit 0 when no service died from
input or crashed, every kill was recovered, no run hung (`--wall-limit`) and no run claimed a
wrong success; 1 otherwise.
"""
from __future__ import annotations

import argparse
import contextlib
import datetime as dt
import io
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from wolfnav.bench import chaos_logs, chaos_payloads
from wolfnav.bench.report import Progress, parse_names, print_table, write_json
from wolfnav.netutil import pid_running

KINDS = ("kill", "stop", "flood", "far_goal", "bad_map", "fake_success")
# How often each kind is drawn. A fake success ends the run at once (while the verdict trusts it),
# so it is drawn rarely and always comes last; kills and floods, the commonest faults, most often.
WEIGHTS = {"kill": 3.0, "stop": 2.0, "flood": 3.0, "far_goal": 1.0, "bad_map": 1.0, "fake_success": 0.5}
INPUT_KINDS = frozenset({"flood", "far_goal", "bad_map", "fake_success"})
KILLABLE = ("recorder", "mapserver", "planner", "controller")
STOPPABLE = KILLABLE + ("sim",)
FLOOD_SIZE = 60  # payloads per flood
FLOOD_SPACING_S = 0.01
STATE_TIMEOUT_S = 90.0  # wall seconds for the launcher to write run.json
POLL_S = 0.05
RECOVERY_DUE_S = 3.0  # wall seconds from a kill in which the run may end before a restart was due
                      # (the launcher's first backoff is 0.5 s, a service starts in about 1 s)
BURST_S = 0.3  # wall seconds after a SIGCONT in which cmd_vel are counted (issue 18, item 7)
RUN_COLUMNS = ["run", "mode", "outcome", "ground_truth", "faults", "restarts", "deaths", "kills_recovered",
               "recover_s", "lost_msgs", "stop_burst", "wall_s"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--runs", type=int, default=10, help="number of runs (default 10)")
    p.add_argument("--seed", type=int, default=0, help="run i draws its faults (and runs) with seed + i (default 0)")
    p.add_argument("--rate", default="0,1", help="sim rates the runs cycle through: 0 lockstep, 1 real time (default 0,1)")
    p.add_argument("--scenario", default="paper-s1", help="scenario of every run (default paper-s1, static)")
    p.add_argument("--faults", default=",".join(KINDS), help=f"kinds to draw from, comma-separated (default {','.join(KINDS)})")
    p.add_argument("--per-run", type=int, default=3, help="faults per run (default 3)")
    p.add_argument("--window", type=float, default=10.0, metavar="S",
                   help="faults fall in sim seconds 0.5 .. S after the start (default 10)")
    p.add_argument("--plan", default="", metavar="KIND[:TARGET]@T,...",
                   help="the same faults in every run instead of random ones, e.g. flood:map@1,kill:controller@3")
    p.add_argument("--timeout", type=float, default=40.0, metavar="S",
                   help="sim seconds per run (default 40; paper-s1 takes 15 undisturbed)")
    p.add_argument("--wall-limit", type=float, default=120.0, metavar="S",
                   help="wall seconds before a run is stopped as hung (default 120)")
    p.add_argument("--out", default="logs/bench", help="folder for JSON, tables and run folders (default logs/bench)")


# --- the fault plan ---------------------------------------------------------------------------

@dataclass
class Fault:
    kind: str
    at_s: float  # sim seconds after the start
    target: str = ""  # service (kill, stop) or bus key (flood); "" = drawn by prepare()
    duration_s: float = 0.0  # stop: wall seconds before SIGCONT
    injected_sim_s: float | None = None  # when it went out, None when the run ended first
    injected_mono: float | None = None
    detail: str = ""
    payloads: list = field(default_factory=list, repr=False)  # (key, bytes), made before the run

    def public(self) -> dict:
        return {k: v for k, v in asdict(self).items() if k not in ("injected_mono", "payloads")}

    def label(self) -> str:
        return f"{self.kind}{':' + self.target if self.target else ''}@{self.at_s:g}"


def draw_plan(rng: np.random.Generator, kinds: list[str], per_run: int, window_s: float) -> list[Fault]:
    """`per_run` faults of the given kinds at random sim times, targets and payloads drawn."""
    weights = np.array([WEIGHTS[k] for k in kinds])
    drawn = list(rng.choice(kinds, size=per_run, p=weights / weights.sum())) if per_run else []
    drawn.sort(key=lambda k: k == "fake_success")  # stable: the others keep their draw order
    faults = []
    for kind, at in zip(drawn, sorted(rng.uniform(0.5, max(0.6, window_s), per_run))):
        f = Fault(str(kind), round(float(at), 2))
        if f.kind == "stop":
            f.duration_s = round(float(rng.uniform(0.5, 3.0)), 2)
        prepare(f, rng)
        faults.append(f)
    return faults


def parse_kinds(text: str) -> list[str]:
    return parse_names(text, KINDS, "--faults", "fault kind")


def parse_plan(text: str) -> list[Fault]:
    """`kind[:target]@t,...` (stop takes `stop:sim@2/1.5` for 1.5 s) into faults, in time order."""
    from wolfnav import topics
    from wolfnav.errors import InputError

    faults = []
    for item in (s.strip() for s in text.split(",") if s.strip()):
        head, _, when = item.partition("@")
        kind, _, target = head.partition(":")
        at, _, dur = when.partition("/")
        try:
            f = Fault(kind, float(at), target, float(dur) if dur else 1.0 if kind == "stop" else 0.0)
        except ValueError:
            raise InputError(f"{item!r} is not KIND[:TARGET]@SECONDS", field="--plan") from None
        ok_target = {"kill": KILLABLE, "stop": STOPPABLE, "flood": tuple(topics.TOPICS)}.get(kind, ("",))
        if kind not in KINDS or (target and target not in ok_target) or not math.isfinite(f.at_s):
            raise InputError(f"{item!r}: kind one of {', '.join(KINDS)}, target one of {', '.join(ok_target)}",
                             field="--plan")
        faults.append(f)
    return sorted(faults, key=lambda f: f.at_s)


def parse_rates(text: str) -> list[float]:
    from wolfnav.errors import InputError

    try:
        rates = [float(r) for r in text.split(",") if r.strip()]
    except ValueError:
        rates = []
    if not rates or any(not (r >= 0 and math.isfinite(r)) for r in rates):
        raise InputError(f"not a comma-separated list of rates >= 0: {text!r}", field="--rate")
    return rates


# --- the bench's own bus client ---------------------------------------------------------------

class Tap:
    """The bench on the run's bus: hears everything (wall time of every sample, sim time, cmd_vel,
    liveliness) and publishes the faults. Its own payloads are remembered, so that nothing it
    sent counts as the run's data or ground truth."""

    def __init__(self, endpoint: str):
        from wolfnav.bus import BusOptions, Node

        self.node = Node("chaos", BusOptions(connect=[endpoint]), strict=False, token=False)
        self.sent: set[bytes] = set()
        self.sample_wall_ns: list[int] = []
        self.cmd_vel_mono: list[float] = []
        self.alive_up: dict[str, list[float]] = {}
        self.sim_t = 0.0
        self.odom: tuple[float, float, float] | None = None  # (x, y, sim t) of the latest odom heard
        self._pubs: dict[str, object] = {}
        self._senders: list[threading.Thread] = []
        self._lock = threading.Lock()
        self.node.subscribe_raw("**", self._on_sample, history=False)
        self.node.watch_alive(self._on_alive)

    def _on_sample(self, key: str, payload: bytes, _recv_ns: int) -> None:
        with self._lock:
            self.sample_wall_ns.append(time.time_ns())
            if payload in self.sent:
                return
        if key == "cmd_vel":
            self.cmd_vel_mono.append(time.monotonic())
        elif key == "clock":
            from wolfnav.schemas import codec
            from wolfnav.schemas.messages import to_sec

            try:
                self.sim_t = max(self.sim_t, to_sec(codec.decode("rosgraph_msgs/msg/Clock", payload).clock))
            except codec.DecodeError:
                pass
        elif key == "odom":
            # the sim's pose as heard live, independent of the recorder (which a fault may stop)
            from wolfnav.schemas import codec
            from wolfnav.schemas.messages import odom_state, to_sec

            try:
                odom = codec.decode("nav_msgs/msg/Odometry", payload)
            except codec.DecodeError:
                return
            t = to_sec(odom.header.stamp)
            if self.odom is None or t >= self.odom[2]:
                x, y, *_ = odom_state(odom)
                self.odom = (x, y, t)

    def _on_alive(self, service: str, up: bool) -> None:
        if up:
            self.alive_up.setdefault(service, []).append(time.monotonic())

    def put(self, key: str, payload: bytes) -> None:
        if key not in self._pubs:
            self._pubs[key] = self.node.raw_publisher(key)
        with self._lock:
            self.sent.add(payload)
        self._pubs[key].put(payload)

    def put_all(self, payloads: list[tuple[str, bytes]], spacing_s: float) -> None:
        """Send in a thread of its own, `spacing_s` apart (close() waits for them)."""
        def send() -> None:
            for key, payload in payloads:
                if self.node.stop.is_set():
                    return
                self.put(key, payload)
                time.sleep(spacing_s)

        th = threading.Thread(target=send, name="chaos-send", daemon=True)
        self._senders.append(th)
        th.start()

    def close(self) -> None:
        for th in self._senders:
            th.join(5.0)
        self.node.close()


# --- one run ----------------------------------------------------------------------------------

@dataclass
class Incarnation:
    """One process of a service, from the pid the launcher wrote to its end."""
    service: str
    pid: int
    log_from: int  # byte offset in the service's log (appended to by every restart) where its share starts
    started_mono: float
    ended_mono: float | None = None
    log_text: str = ""  # its part of the log, read when it ended
    log_to: int = 0
    killed: bool = False  # by the bench
    sim_t_end: float | None = None


@dataclass
class RunContext:
    index: int
    rate: float
    seed: int
    scenario: str
    folder: Path
    faults: list[Fault]
    record: Path = field(init=False)
    services_dir: Path = field(init=False)

    def __post_init__(self):
        self.record = self.folder / f"run-{self.index}.mcap"
        self.services_dir = self.folder / f"run-{self.index}.services"


def _log_size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0


def _read_from(path: Path, offset: int) -> str:
    try:
        with open(path, "rb") as f:
            f.seek(offset)
            return f.read().decode(errors="replace")
    except OSError:
        return ""


# Launchers and service pids of runs in progress: a bench interrupted in a way that skips its
# `finally` (a test's timeout) leaves nothing behind if its caller calls stop_leftovers().
_LIVE: dict[int, tuple[subprocess.Popen, dict[int, "Incarnation"]]] = {}


def stop_leftovers() -> None:
    for launcher, incarnations in list(_LIVE.values()):
        _finish_launcher(launcher, incarnations)
    _LIVE.clear()


def launch_argv(ctx: RunContext, timeout_s: float) -> list[str]:
    return [sys.executable, "-m", "wolfnav.cli", "run", ctx.scenario, "--rate", f"{ctx.rate:g}",
            "--seed", str(ctx.seed), "--timeout", f"{timeout_s:g}", "--json", "--quiet",
            "--record", str(ctx.record), "--service-logs", str(ctx.services_dir)]


def run_chaos(ctx: RunContext, timeout_s: float, wall_limit_s: float) -> dict:
    """One run with its faults injected; the raw observations (see `assess` for the verdicts)."""
    ctx.folder.mkdir(parents=True, exist_ok=True)
    out_path, err_path = ctx.folder / f"run-{ctx.index}.out", ctx.folder / f"run-{ctx.index}.launcher.log"
    t0 = time.monotonic()
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        launcher = subprocess.Popen(launch_argv(ctx, timeout_s), stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                    start_new_session=True)
    obs = {"incarnations": [], "stopped": [], "kills": [], "hung": False, "state_missing": False}
    incarnations: dict[int, Incarnation] = {}
    stopped: dict[int, float] = {}  # pid -> monotonic time of its SIGCONT
    tap = None
    _LIVE[launcher.pid] = (launcher, incarnations)
    try:
        state = _wait_state(ctx.services_dir / "run.json", launcher)
        if state is None:
            obs["state_missing"] = True
        else:
            tap = Tap(state["endpoint"])
            pending = list(ctx.faults)
            while launcher.poll() is None:
                now = time.monotonic()
                if now - t0 > wall_limit_s:
                    obs["hung"] = True
                    break
                _track(ctx, _read_state(ctx.services_dir / "run.json") or state, incarnations, tap, now)
                for pid, resume_at in list(stopped.items()):
                    if now >= resume_at:
                        _signal(pid, signal.SIGCONT)
                        del stopped[pid]
                        for entry in obs["stopped"]:
                            if entry["pid"] == pid and "resumed_mono" not in entry:
                                entry["resumed_mono"] = time.monotonic()
                while pending and tap.sim_t >= pending[0].at_s:
                    _inject(pending.pop(0), incarnations, tap, stopped, obs)
                time.sleep(POLL_S)
            _track(ctx, _read_state(ctx.services_dir / "run.json") or state, incarnations, tap, time.monotonic())
    finally:
        for pid in stopped:
            _signal(pid, signal.SIGCONT)
        _finish_launcher(launcher, incarnations)
        _LIVE.pop(launcher.pid, None)
        if tap is not None:
            obs["tap"] = {"sample_wall_ns": tap.sample_wall_ns, "cmd_vel_mono": tap.cmd_vel_mono,
                          "alive_up": tap.alive_up, "sent": tap.sent, "sim_t": tap.sim_t, "odom": tap.odom}
            tap.close()
    obs["wall_s"] = time.monotonic() - t0
    obs["exit_code"] = launcher.returncode
    obs["stdout"] = out_path.read_text(errors="replace")
    obs["launcher_log"] = err_path.read_text(errors="replace")
    obs["incarnations"] = list(incarnations.values())
    return obs


def _wait_state(path: Path, launcher: subprocess.Popen) -> dict | None:
    deadline = time.monotonic() + STATE_TIMEOUT_S
    while time.monotonic() < deadline and launcher.poll() is None:
        state = _read_state(path)
        if state is not None:
            return state
        time.sleep(POLL_S)
    return None


def _read_state(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None  # not written yet, or caught mid-replace


def _track(ctx: RunContext, state: dict, incarnations: dict[int, Incarnation], tap: Tap, now: float) -> None:
    """New pids become incarnations; ended ones get their end time and their share of the log."""
    for service, pid in state.get("pids", {}).items():
        if pid not in incarnations:
            # a restarted service appends to the same log: its share starts where the last one's ended
            earlier = [i for i in incarnations.values() if i.service == service]
            start = earlier[-1].log_to if earlier else 0
            incarnations[pid] = Incarnation(service, pid, start, now)
    for inc in incarnations.values():
        if inc.ended_mono is None and not pid_running(inc.pid):
            log = ctx.services_dir / f"{inc.service}.log"
            inc.ended_mono, inc.sim_t_end = now, tap.sim_t
            inc.log_to = _log_size(log)
            inc.log_text = _read_from(log, inc.log_from)


def _current(incarnations: dict[int, Incarnation], service: str) -> Incarnation | None:
    live = [i for i in incarnations.values() if i.service == service and i.ended_mono is None]
    return live[-1] if live else None


def _signal(pid: int, signum: int) -> bool:
    try:
        os.killpg(pid, signum)  # every service leads its own process group
        return True
    except (ProcessLookupError, PermissionError):
        return False


def _inject(f: Fault, incarnations, tap: Tap, stopped: dict, obs: dict) -> None:
    f.injected_sim_s, f.injected_mono = round(tap.sim_t, 3), time.monotonic()
    if f.kind in ("kill", "stop"):
        inc = _current(incarnations, f.target)
        if inc is None or not pid_running(inc.pid):
            f.detail, f.injected_sim_s = f"{f.target} not running: skipped", None
            return
        if f.kind == "kill":
            inc.killed = _signal(inc.pid, signal.SIGKILL)
            if inc.killed:
                obs["kills"].append({"service": f.target, "pid": inc.pid, "mono": time.monotonic(),
                                     "sim_s": f.injected_sim_s})
                f.detail = f"SIGKILL {f.target} (pid {inc.pid})"
        elif _signal(inc.pid, signal.SIGSTOP):
            stopped[inc.pid] = time.monotonic() + f.duration_s
            obs["stopped"].append({"service": f.target, "pid": inc.pid, "duration_s": f.duration_s})
            f.detail = f"SIGSTOP {f.target} for {f.duration_s:g} s"
        return
    tap.put_all(f.payloads, FLOOD_SPACING_S)  # in a thread: the bench keeps watching meanwhile


def prepare(f: Fault, rng: np.random.Generator) -> None:
    """Draw the fault's target and make its payloads now, so that sending them takes no encoding
    time at the moment of injection (stamped with the planned sim time)."""
    from wolfnav import topics

    t = f.at_s
    if f.kind == "flood":
        keys = list(topics.TOPICS)
        f.target = f.target or keys[int(rng.integers(len(keys)))]
        kinds: dict[str, int] = {}
        for _ in range(FLOOD_SIZE):
            kind, payload = chaos_payloads.garbage(rng, f.target, t)
            kinds[kind] = kinds.get(kind, 0) + 1
            f.payloads.append((f.target, payload))
        f.detail = f"{FLOOD_SIZE} on {f.target}: " + ", ".join(f"{k} {n}" for k, n in sorted(kinds.items()))
        return
    if f.kind == "far_goal":
        f.target, (f.detail, payload) = "goal_pose", chaos_payloads.far_goal(rng, t)
    elif f.kind == "bad_map":
        f.target, (f.detail, payload) = "map", chaos_payloads.mismatched_map(rng, t)
    elif f.kind == "fake_success":
        f.target, (f.detail, payload) = "sim/status", chaos_payloads.fake_success(t)
    else:
        pool = KILLABLE if f.kind == "kill" else STOPPABLE
        f.target = f.target or pool[int(rng.integers(len(pool)))]
        return
    f.payloads.append((f.target, payload))


def _finish_launcher(launcher: subprocess.Popen, incarnations: dict[int, Incarnation]) -> None:
    """A launcher still running is stopped (SIGINT, then SIGKILL); services it left are killed."""
    if launcher.poll() is None:
        _signal(launcher.pid, signal.SIGINT)
        try:
            launcher.wait(30.0)
        except subprocess.TimeoutExpired:
            _signal(launcher.pid, signal.SIGKILL)
            launcher.wait(10.0)
    for inc in incarnations.values():
        if pid_running(inc.pid):  # an orphan of a launcher that died or was killed
            _signal(inc.pid, signal.SIGCONT)
            _signal(inc.pid, signal.SIGKILL)


# --- verdicts ---------------------------------------------------------------------------------

def classify_death(inc: Incarnation, faults: list[Fault], status: int | None) -> dict:
    """Why one process ended mid-run: kill (the bench's), input (by itself, a traceback in its log,
    after an input fault), crash (a traceback, no input fault before it), exit (no traceback)."""
    tb = chaos_logs.last_traceback(inc.log_text)
    before = [f for f in faults if f.kind in INPUT_KINDS and f.injected_mono is not None
              and inc.ended_mono is not None and f.injected_mono <= inc.ended_mono]
    cause = "kill" if inc.killed else "input" if tb and before else "crash" if tb else "exit"
    out = {"service": inc.service, "pid": inc.pid, "cause": cause, "status": status, "sim_s": inc.sim_t_end,
           "traceback": tb if cause != "kill" else None}
    if cause == "input":
        out["after_fault"] = f"{before[-1].label()} ({before[-1].detail})"
    return out


def assess(ctx: RunContext, obs: dict, goal: tuple[float, float], tolerance_m: float) -> dict:
    """The run's report: outcome, ground truth, deaths and their causes, kills and their recovery."""
    from wolfnav.bench.runs import _last_json

    summary = _last_json(obs["stdout"]) or {}
    tap = obs.get("tap") or {"sample_wall_ns": [], "cmd_vel_mono": [], "alive_up": {}, "sent": set(), "sim_t": 0.0}
    exits = chaos_logs.launcher_exits(obs["launcher_log"] + "\n" + str(summary.get("reason", "")))
    report = {"run": ctx.index, "rate": ctx.rate, "seed": ctx.seed, "scenario": ctx.scenario,
              "exit_code": obs["exit_code"], "wall_s": round(obs["wall_s"], 1), "hung": obs["hung"],
              "sim_s_reached": round(tap["sim_t"], 2),
              "reached": bool(summary.get("reached")), "reason": summary.get("reason", ""),
              "summary": summary or None,
              "restarts": summary.get("restarts") or chaos_logs.launcher_restarts(obs["launcher_log"]),
              "faults": [f.public() for f in ctx.faults]}
    if not summary:
        tb = chaos_logs.last_traceback(obs["launcher_log"])
        report["error"] = ("launcher: " + tb) if tb else "no summary: " + (
            "hung, stopped by the bench" if obs["hung"] else "run.json never written" if obs["state_missing"]
            else f"exit {obs['exit_code']}")

    # deaths: the first n ends of each service are those the launcher saw mid-run (n = its exit lines);
    # later ends are the launcher's own stop at the end of the run
    deaths = []
    by_service: dict[str, list[Incarnation]] = {}
    for inc in sorted(obs["incarnations"], key=lambda i: i.ended_mono or math.inf):
        by_service.setdefault(inc.service, []).append(inc)
    for service, incs in by_service.items():
        statuses = [code for name, code in exits if name == service]
        for k, inc in enumerate(incs):
            if inc.ended_mono is None:
                continue
            if k < len(statuses) or inc.killed:
                deaths.append(classify_death(inc, ctx.faults, statuses[k] if k < len(statuses) else None))
    if not summary and chaos_logs.last_traceback(obs["launcher_log"]):
        # the launcher is on the bus too (it reads sim/status, odom and the statuses): it can die from input
        launcher = Incarnation("launcher", 0, 0, 0.0, ended_mono=math.inf, log_text=obs["launcher_log"],
                               sim_t_end=tap["sim_t"])
        deaths.append(classify_death(launcher, ctx.faults, obs["exit_code"]))
    report["deaths"] = sorted(deaths, key=lambda d: d["sim_s"] or 0.0)

    # tracebacks the services logged and lived on (a handler that caught and logged its error)
    fatal = {(d["service"], d["traceback"]) for d in deaths if d["traceback"]}
    survived = {}
    for log in sorted(ctx.services_dir.glob("*.log")):
        lines = [tb for tb in chaos_logs.tracebacks(log.read_text(errors="replace")) if (log.stem, tb) not in fatal]
        if lines:
            survived[log.stem] = {"count": len(lines), "last": sorted(set(lines))[:3]}
    report["survived_tracebacks"] = survived

    ends = [i.ended_mono for i in obs["incarnations"] if i.service == "sim" and i.ended_mono is not None]
    run_end = min(ends) if ends else math.inf  # the sim is never restarted: it ends with the run
    report["kills"] = [_kill_report(ctx, k, obs, tap, run_end) for k in obs["kills"]]
    report["stops"] = [_stop_report(st, tap, ctx.rate > 0) for st in obs["stopped"]]
    report["ground_truth"] = _ground_truth(ctx, tap["sent"], goal, tolerance_m, tap.get("odom"))
    gt = report["ground_truth"]
    report["wrong_success"] = report["reached"] and not gt.get("within", False)
    return report


def _kill_report(ctx: RunContext, kill: dict, obs: dict, tap: dict, run_end_mono: float) -> dict:
    """recovered: True (its token came back), False, or None when the run ended less than
    RECOVERY_DUE_S after the kill (the launcher stopped everyone before a restart was due)."""
    t = kill["mono"]
    ups = [u for u in tap["alive_up"].get(kill["service"], []) if u > t]
    cmds = [c for c in tap["cmd_vel_mono"] if c > t]
    recovered = True if ups else (None if run_end_mono - t < RECOVERY_DUE_S else False)
    out = {"service": kill["service"], "sim_s": kill["sim_s"], "recovered": recovered,
           "recover_s": round(ups[0] - t, 3) if ups else None,
           "next_cmd_vel_s": round(cmds[0] - t, 3) if cmds else None}
    if kill["service"] == "recorder":
        out["data"] = _recorder_loss(ctx, kill, obs, tap)
    return out


def _stop_report(stop: dict, tap: dict, real_time: bool) -> dict:
    """After SIGCONT: how soon cmd_vel came, and at real time how many within BURST_S (a controller
    that answers the scans queued while it was stopped sends a burst the base applies at once;
    lockstep has no wall-clock pace to compare with)."""
    out = {"service": stop["service"], "duration_s": stop["duration_s"]}
    t = stop.get("resumed_mono")
    if t is not None:
        cmds = [c - t for c in tap["cmd_vel_mono"] if c > t]
        out["next_cmd_vel_s"] = round(cmds[0], 3) if cmds else None
        if real_time:
            out["cmd_vel_in_burst"] = sum(1 for c in cmds if c <= BURST_S)
    return out


def _recorder_loss(ctx: RunContext, kill: dict, obs: dict, tap: dict) -> dict:
    """Messages in the part the killed recorder left and in the next one, and the samples the bus
    carried between the two (no recorder listening): the data lost to this kill."""
    recorders = sorted((i for i in obs["incarnations"] if i.service == "recorder"), key=lambda i: i.started_mono)
    restart = next((n for n, i in enumerate(recorders) if i.pid == kill["pid"]), 0)
    before = chaos_logs.part_span(chaos_logs.read_part(chaos_logs.part_path(ctx.record, restart)))
    after = chaos_logs.part_span(chaos_logs.read_part(chaos_logs.part_path(ctx.record, restart + 1)))
    lo = before[2] if before else 0
    hi = after[1] if after else math.inf
    lost = sum(1 for ns in tap["sample_wall_ns"] if lo < ns < hi)
    return {"before": before[0] if before else 0, "after": after[0] if after else 0, "lost": lost,
            "gap_s": round((hi - lo) / 1e9, 3) if before and after else None}


def _ground_truth(ctx: RunContext, sent: set[bytes], goal, tolerance_m: float,
                  heard: tuple[float, float, float] | None = None) -> dict:
    """The robot's final pose: the latest of the sim's odom in the recording and as the bench heard
    it live (`heard`, its own publications left out in both). A recording whose last odom is older
    than the one heard is incomplete (a stopped or killed recorder missed the end): it is reported
    as such (`log_ends_s`), and the pose heard live is the truth."""
    logs = [chaos_logs.read_part(p) for p in chaos_logs.recording_parts(ctx.record)]
    recorded = chaos_logs.final_pose(logs, sent)
    poses = [p for p in (recorded, heard) if p is not None]
    if not poses:
        return {"known": False}
    x, y, t = max(poses, key=lambda p: p[2])
    d = math.hypot(goal[0] - x, goal[1] - y)
    out = {"known": True, "x": round(x, 3), "y": round(y, 3), "sim_s": round(t, 3), "distance_m": round(d, 3),
           "within": d <= tolerance_m + 1e-9, "parts": len([lg for lg in logs if lg is not None])}
    if recorded is None or recorded[2] < t - 1e-9:
        out["log_ends_s"] = round(recorded[2], 3) if recorded is not None else None
    return out


def findings(report: dict) -> list[str]:
    """The acceptance breaches of one run, one line each."""
    i, out = report["run"], []
    for d in report["deaths"]:
        if d["cause"] == "input":
            out.append(f"run {i}: {d['service']} DIED FROM INPUT after {d['after_fault']}: {d['traceback']}")
        elif d["cause"] == "crash":
            out.append(f"run {i}: {d['service']} crashed (no input fault before): {d['traceback']}")
        elif d["cause"] == "exit":
            out.append(f"run {i}: {d['service']} exited by itself with status {d['status']} (no traceback)")
    for k in report["kills"]:
        if k["recovered"] is False:
            out.append(f"run {i}: killed {k['service']} at {k['sim_s']} s never came back")
    sent = [f"{f['kind']}{':' + f['target'] if f['target'] else ''}@{f['injected_sim_s']:g}"
            for f in report.get("faults", []) if f["injected_sim_s"] is not None]
    if report["wrong_success"]:
        gt = report["ground_truth"]
        where = f"{gt['distance_m']:.2f} m from the goal" if gt.get("known") else "with no odom recorded"
        out.append(f"run {i}: WRONG SUCCESS: the run reported reached with the robot {where} "
                   f"(faults sent: {', '.join(sent) or 'none'})")
    if report.get("hung"):
        out.append(f"run {i}: HUNG: sim time at {report['sim_s_reached']} s after {report['wall_s']} s of wall "
                   f"time, stopped by the bench (faults sent: {', '.join(sent) or 'none'})")
    if "error" in report:
        out.append(f"run {i}: {report['error']}")
    return out


# --- tables and main --------------------------------------------------------------------------

def table_row(r: dict) -> dict:
    gt = r["ground_truth"]
    kills = r["kills"]
    truth = "?"
    if gt.get("known"):
        truth = f"{gt['distance_m']:.2f} m" + (" ok" if gt["within"] else "")
        if "log_ends_s" in gt:  # the recording missed the end: the truth is the pose heard live
            ends = gt["log_ends_s"]
            truth += " (log: no odom)" if ends is None else f" (log ends {ends:g} s)"
    lost = [str(k["data"]["lost"]) for k in kills if "data" in k]
    return {
        "run": r["run"], "mode": "lockstep" if r["rate"] == 0 else f"rate {r['rate']:g}",
        "outcome": "HUNG" if r.get("hung") else "reached" if r["reached"] else (
            r.get("error") or r["reason"] or "failed").splitlines()[0][:48],
        "ground_truth": truth,
        "faults": " ".join(f["kind"] + (":" + f["target"] if f["target"] else "") + f"@{f['at_s']:g}"
                           + ("" if f["injected_sim_s"] is not None else "(not sent)") for f in r["faults"]),
        "restarts": " ".join(f"{s} {n}" for s, n in r["restarts"].items()) or "-",
        "deaths": " ".join(f"{d['service']}:{d['cause']}" for d in r["deaths"]) or "-",
        "kills_recovered": (f"{sum(k['recovered'] is True for k in kills)}/{sum(k['recovered'] is not None for k in kills)}"
                            + (f" ({sum(k['recovered'] is None for k in kills)} at the end)"
                               if any(k["recovered"] is None for k in kills) else "")) if kills else "-",
        "recover_s": " ".join(f"{k['recover_s']:.2f}" for k in kills if k["recover_s"] is not None) or "-",
        "lost_msgs": " ".join(lost) or "-",
        "stop_burst": " ".join(f"{st['service']} {st['cmd_vel_in_burst']}" for st in r["stops"]
                               if "cmd_vel_in_burst" in st) or "-",
        "wall_s": r["wall_s"],
    }


def totals(reports: list[dict]) -> dict:
    kills = [k for r in reports for k in r["kills"]]
    rec = [k["recover_s"] for k in kills if k["recover_s"] is not None]
    deaths = [d for r in reports for d in r["deaths"]]
    return {
        "runs": len(reports),
        "reached": sum(r["reached"] for r in reports),
        "at_goal_ground_truth": sum(bool(r["ground_truth"].get("within")) for r in reports),
        "wrong_successes": sum(r["wrong_success"] for r in reports),
        "died_from_input": sum(d["cause"] == "input" for d in deaths),
        "crashed": sum(d["cause"] == "crash" for d in deaths),
        "kills": len(kills), "kills_recovered": sum(k["recovered"] is True for k in kills),
        "kills_at_the_end": sum(k["recovered"] is None for k in kills),
        "recordings_incomplete": sum("log_ends_s" in r["ground_truth"] for r in reports),
        "recover_s_mean": float(np.mean(rec)) if rec else None, "recover_s_max": max(rec) if rec else None,
        "recorder_lost_msgs": [k["data"]["lost"] for k in kills if "data" in k],
        "restarts": sum(sum(r["restarts"].values()) for r in reports),
        "hung": sum(bool(r.get("hung")) for r in reports),
        "errors": sum("error" in r for r in reports),
    }


def main(args: argparse.Namespace) -> int:
    from wolfnav.errors import InputError
    from wolfnav.world.scenario import load_scenario

    if args.runs < 1:
        raise InputError(f"must be >= 1, got {args.runs}", field="--runs")
    if args.per_run < 0:
        raise InputError(f"must be >= 0, got {args.per_run}", field="--per-run")
    rates, kinds = parse_rates(args.rate), parse_kinds(args.faults)
    fixed = parse_plan(args.plan) if args.plan else None
    scenario = load_scenario(args.scenario)
    stamp = dt.datetime.now(dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    out = Path(args.out)
    folder = out / f"chaos-{stamp}"
    bar = Progress(args.runs, "chaos")
    reports = []
    t0 = time.perf_counter()
    for i in range(args.runs):
        rng = np.random.default_rng(args.seed + i)
        if fixed is None:
            faults = draw_plan(rng, kinds, args.per_run, args.window)
        else:
            faults = [Fault(f.kind, f.at_s, f.target, f.duration_s) for f in fixed]
            for f in faults:
                prepare(f, rng)
        ctx = RunContext(i, rates[i % len(rates)], args.seed + i, args.scenario, folder, faults)
        obs = run_chaos(ctx, args.timeout, args.wall_limit)
        report = assess(ctx, obs, scenario.robot.goal, scenario.robot.goal_tolerance_m)
        report["findings"] = findings(report)
        reports.append(report)
        for line in report["findings"]:
            sys.stderr.write("\r\x1b[K" + line + "\n")
        bar.step(note=f"run {i}: {table_row(report)['outcome']}")
    wall_s = time.perf_counter() - t0
    tot = totals(reports)
    every = [line for r in reports for line in r["findings"]]
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        print_table([table_row(r) for r in reports], RUN_COLUMNS, title=(
            f"chaos on {args.scenario}: {args.runs} run(s), rates {args.rate}, seed {args.seed}, "
            f"{'plan ' + args.plan if fixed is not None else f'{args.per_run} fault(s) per run from {args.faults}'}, "
            f"wall {wall_s:.0f} s. ground_truth: the robot's final distance to the goal (sim odom, recorded or heard live)"))
        print()
        print("totals: " + ", ".join(f"{k} {v if not isinstance(v, float) else round(v, 3)}" for k, v in tot.items()))
        print("findings:" if every else "findings: none (no death from input, every kill recovered, no wrong success)")
        for line in every:
            print("  " + line)
    print(text.getvalue(), end="")
    payload = {"scenario": args.scenario, "runs_asked": args.runs, "seed": args.seed, "rates": rates,
               "faults": kinds, "per_run": args.per_run, "window_s": args.window, "plan": args.plan or None,
               "timeout_s": args.timeout, "wall_s": wall_s, "folder": str(folder), "totals": tot,
               "findings": every, "runs": reports}
    path = write_json("chaos", payload, out)
    path.with_suffix(".txt").write_text(text.getvalue())
    print(f"written {path} and {path.with_suffix('.txt')}; runs' logs in {folder}")
    return 1 if every else 0
