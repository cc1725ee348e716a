"""Perf part `wall`: the wall time of whole fresh commands, as a user pays it (issue targets:
`wolfnav run paper-s2 --rate 0` under 2.5 s, `wolfnav plan paper-s1` under 0.8 s).

- run_wall: a whole `wolfnav run paper-s2 --rate 0` process (recording into a temporary folder):
  interpreter and imports, the router, every service's start-up and liveliness, the lockstep run,
  the stop of every service and the recorder finishing its MCAP.
- plan_wall: a fresh `wolfnav plan paper-s1 --json` process; its load_ms (the numba kernels'
  import and cache load) in the note.
Medians of 3 (quick: 1). Wall times scale with the machine's load: the 1-minute load average is
in each note, and rows only compare when measured side by side.
"""
from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RUN_SCENARIO = "paper-s2"
PLAN_SCENARIO = "paper-s1"


def timed(argv: list[str], timeout_s: float = 300.0) -> tuple[float, subprocess.CompletedProcess]:
    """Wall seconds of one process from spawn to exit, and its result (stdout kept)."""
    t = time.perf_counter()
    done = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, timeout=timeout_s)
    return time.perf_counter() - t, done


def median_wall(argv: list[str], runs: int) -> tuple[float, list[subprocess.CompletedProcess]]:
    """Median wall seconds over `runs` fresh processes of argv, and their results."""
    walls, results = [], []
    for _ in range(runs):
        wall, done = timed(argv)
        walls.append(wall)
        results.append(done)
    return statistics.median(walls), results


def _wolfnav(*args: str) -> list[str]:
    return [sys.executable, "-m", "wolfnav.cli", *args]


def measure(quick: bool) -> list[dict]:
    runs = 1 if quick else 3
    rows = []
    with tempfile.TemporaryDirectory(prefix="wolfnav-wall-") as tmp:
        log = str(Path(tmp) / "run.mcap")
        wall, results = median_wall(_wolfnav("run", RUN_SCENARIO, "--rate", "0", "--quiet", "--json", "--record", log), runs)
        reached = sum(bool(r.returncode == 0 and json.loads(r.stdout or "{}").get("reached")) for r in results)
        rows.append({"metric": f"run_wall: whole `wolfnav run {RUN_SCENARIO} --rate 0` process", "value": round(wall, 2),
                     "unit": "s", "target": "< 2.5 s",
                     "note": f"median of {runs}, {reached}/{runs} reached; load {os.getloadavg()[0]:.2f}"})
    wall, results = median_wall(_wolfnav("plan", PLAN_SCENARIO, "--json"), runs)
    loads = [json.loads(r.stdout)["load_ms"] for r in results if r.returncode == 0 and r.stdout.strip()]
    load = f"load_ms median {statistics.median(loads):.0f}" if loads else "no plan printed"
    rows.append({"metric": f"plan_wall: fresh `wolfnav plan {PLAN_SCENARIO}` process", "value": round(wall, 2),
                 "unit": "s", "target": "< 0.8 s",
                 "note": f"median of {runs}; {load}; load {os.getloadavg()[0]:.2f}"})
    return rows
