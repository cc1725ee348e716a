"""Perf part `e2e`: the whole stack as `wolfnav run` starts it, one OS process per service.

- Lockstep real-time factor per packaged scenario (gsgwo + idwa, seed 0, `--rate 0`): sim seconds
  driven ÷ wall seconds of the driving phase, both from the recording: from the last odom at the
  first instant (lockstep time starts at the first plan, so process start-up, liveliness waits and
  the first plan are left out) to the last recorded odom. Sim seconds from the header stamps, wall
  seconds from log_time (one recorder, one clock). Whether the run reached its goal is in the note.
- Scan-to-cmd_vel latency at real time (`--rate 1`), across processes: for each scan, the log_time
  of the cmd_vel that carries its stamp minus the scan's log_time (both received by the recorder
  process, so one clock; wolfnav.report.metrics computes it). The sim's publish and the recorder's
  receive add the same bus hop to both ends, so the difference is controller plus two bus hops.

quick=True: the RTF on paper-s2 alone and the latency over the first 4 sim seconds of paper-s2
(about 40 scans: the test's form, whose numbers are not the measurement).
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from wolfnav.bench.runs import RunSpec, run_one

QUICK_SCENARIOS = ("paper-s2",)
LATENCY_SCENARIO = "paper-s2"


def driving_phase(log) -> tuple[float, float, int]:
    """(sim seconds, wall seconds, odoms) of the driving phase of a recording (see the module doc)."""
    from wolfnav.schemas import messages as m

    odoms = [(m.to_sec(o.header.stamp), msg.log_time_ns) for msg, o in log.decoded("odom")]
    if len(odoms) < 2:
        return 0.0, 0.0, len(odoms)
    t = np.array([s for s, _ in odoms])
    wall_ns = np.array([w for _, w in odoms])
    first = int(np.flatnonzero(t == t.min())[-1])  # the last odom still at the first instant
    return float(t[-1] - t[first]), float(wall_ns[-1] - wall_ns[first]) * 1e-9, len(odoms) - first


def real_time_factor(scenario: str, folder: Path) -> dict:
    from wolfnav.logs.reader import read_log

    spec = RunSpec(scenario, rate=0.0, record=str(folder / f"rtf-{Path(scenario).stem}.mcap"))
    summary = run_one(spec)
    sim_s, wall_s, n = driving_phase(read_log(spec.record)) if Path(spec.record).exists() else (0.0, 0.0, 0)
    outcome = "reached" if summary.get("reached") else f"not reached: {summary.get('reason')}"
    return {"metric": f"lockstep real-time factor ({scenario})", "value": sim_s / wall_s if wall_s > 0 else None,
            "unit": "x", "target": "> 1",
            "note": f"{sim_s:.1f} sim s in {wall_s:.1f} wall s of driving ({n} odoms); whole process "
                    f"{summary['wall_s']:.1f} s; {outcome}"}


def control_latency(scenario: str, timeout_s: float | None, folder: Path) -> dict:
    from wolfnav.logs.reader import read_log
    from wolfnav.report.metrics import run_metrics

    spec = RunSpec(scenario, rate=1.0, timeout_s=timeout_s or 120.0, record=str(folder / "latency.mcap"))
    summary = run_one(spec)
    metrics = run_metrics(read_log(spec.record)) if Path(spec.record).exists() else {}
    answered = metrics.get("topics", {}).get("scan", {}).get("count", 0) - metrics.get("scans_unanswered", 0)
    span = f"first {timeout_s:g} sim s" if timeout_s else f"the whole run ({summary.get('reason')})"
    return {"metric": f"scan -> cmd_vel latency, rate 1 ({scenario})",
            "median": metrics.get("control_latency_ms_median"), "p99": metrics.get("control_latency_ms_p99"),
            "unit": "ms", "target": "< 100 (one scan period)",
            "note": f"{answered} scans answered ({metrics.get('scans_unanswered', '-')} not) over {span}; "
                    "recorder log_time, one clock"}


def measure(quick: bool) -> list[dict]:
    from wolfnav.world.scenario import list_scenarios

    scenarios = QUICK_SCENARIOS if quick else tuple(name for name, _ in list_scenarios())
    with tempfile.TemporaryDirectory(prefix="wolfnav-e2e-") as tmp:
        folder = Path(tmp)
        rows = [real_time_factor(name, folder) for name in scenarios]
        rows.append(control_latency(LATENCY_SCENARIO, 4.0 if quick else None, folder))
    return rows


if __name__ == "__main__":
    from wolfnav.bench.report import print_table

    print_table(measure(quick=False), ["metric", "median", "p99", "value", "unit", "target", "note"])
