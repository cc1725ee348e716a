"""Run `wolfnav run ... --json` as a child process and read its summary; several at once with `run_many`.

    spec = RunSpec("paper-dyn-6", controller="dwa", seed=2, record="logs/bench/x.mcap")
    summary = run_one(spec)                 # the run's JSON keys (docs/interfaces.md §2) plus wall_s, exit_code
    summaries = run_many(specs, jobs=2, on_done=lambda spec, summary: ...)

Each run is its own launcher with its own router on a free port, so runs do not share a bus and
may overlap. Lockstep runs (`rate=0`) wait for every service at every tick, so `jobs` should change
the wall time only; measured on the 2-core dev machine (busy with other work), four lockstep runs
took 30.0 s one at a time and 17.1 s two at a time, with the same outcome, reason and time_s in
each (path_length_m differed by up to 0.2 m then: the live monitor summed whichever odoms came before
the deciding sim/status; it now sums them in stamp order up to that stamp). More than
two at once only queue behind each other. A run at real time (`rate=1`) should run alone: a loaded
machine adds to its latencies.
"""
from __future__ import annotations

import json
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable, Iterable

from wolfnav import lifetime

WALL_MARGIN_S = 120.0  # wall seconds beyond the sim timeout before a child counts as hung


@dataclass(frozen=True)
class RunSpec:
    scenario: str
    planner: str = "gsgwo"
    controller: str = "idwa"
    seed: int = 0
    rate: float = 0.0
    timeout_s: float = 120.0  # sim seconds
    record: str | None = None  # MCAP path; None: --no-record
    flags: tuple[str, ...] = field(default=())  # e.g. ("--no-adaptive-speed",)

    def argv(self) -> list[str]:
        cmd = [sys.executable, "-m", "wolfnav.cli", "run", self.scenario, "--planner", self.planner,
               "--controller", self.controller, "--seed", str(self.seed), "--rate", f"{self.rate:g}",
               "--timeout", f"{self.timeout_s:g}", "--json", "--quiet", *self.flags]
        cmd += ["--record", self.record] if self.record else ["--no-record"]
        return cmd


def run_one(spec: RunSpec, retries: int = 1) -> dict:
    """One `wolfnav run --json`: its summary with `wall_s` (whole process), `exit_code`, `attempts`.

    A child that prints no JSON (a service that failed to start, a crash, exit 2, a hang) is an
    error of the machinery, not an outcome of the run: it is tried again up to `retries` times, and
    if it never gives a summary the result is {"reached": False, "error": <why>, ...} so that a
    batch goes on and its tables can leave it out. `error` carries the last line of stderr.
    """
    for attempt in range(1, retries + 2):
        summary = _attempt(spec)
        summary["attempts"] = attempt
        if "error" not in summary:
            break
    return summary


def _attempt(spec: RunSpec) -> dict:
    t0 = time.perf_counter()
    wall_limit_s = (spec.timeout_s / spec.rate if spec.rate > 0 else spec.timeout_s) + WALL_MARGIN_S
    try:
        proc = subprocess.run(spec.argv(), capture_output=True, text=True, timeout=wall_limit_s,
                              preexec_fn=lifetime.stop_with_parent)  # the run stops if this process ends
    except subprocess.TimeoutExpired:
        return {"reached": False, "collisions": 0, "reason": "error", "error": "hung (wall timeout)",
                "exit_code": None, "wall_s": time.perf_counter() - t0}
    wall = time.perf_counter() - t0
    summary = _last_json(proc.stdout)
    if summary is None:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        summary = {"reached": False, "collisions": 0, "reason": "error",
                   "error": f"no summary (exit {proc.returncode}): {tail}"}
    summary["exit_code"] = proc.returncode
    summary["wall_s"] = wall
    return summary


def _last_json(stdout: str) -> dict | None:
    for line in reversed(stdout.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            try:
                return json.loads(line)
            except json.JSONDecodeError:
                return None
    return None


def run_many(specs: Iterable[RunSpec], jobs: int = 1,
             on_done: Callable[[RunSpec, dict], None] | None = None) -> list[dict]:
    """Every spec's summary, in the order given; `jobs` children at a time."""
    specs = list(specs)

    def one(spec: RunSpec) -> dict:
        summary = run_one(spec)
        if on_done is not None:
            on_done(spec, summary)
        return summary

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        return list(pool.map(one, specs))
