"""`wolfnav report LOG|--last [--json] [--plot FILE.png]`: metrics of a run from its recording alone.

Exit 0 whenever the log could be read (a run that missed its goal is reported, not failed);
2 on a missing or non-MCAP file. A recovered (killed-recorder) log gets a one-line note on stderr.
"""
from __future__ import annotations

import argparse
import json
import sys

from wolfnav.logs.latest import add_log_argument, chosen_log
from wolfnav.logs.reader import read_log
from wolfnav.report.metrics import run_metrics


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_log_argument(p)
    p.add_argument("--json", action="store_true", help="the metrics as one JSON object on stdout")
    p.add_argument("--plot", metavar="FILE.png", help="draw map, obstacles, plans and trajectory")
    p.add_argument("--robot-radius", type=float, metavar="M",
                   help="robot radius for the clearance (default: the log's robot_radius_m metadata)")


def _line(name: str, value) -> str:
    if isinstance(value, float):
        value = f"{value:.3f}"
    return f"  {name:<28} {'-' if value is None else value}"


def main(args: argparse.Namespace) -> int:
    args.log = chosen_log(args, command="report")
    log = read_log(args.log)
    if log.recovered:
        print(f"wolfnav report: note: {log.note}", file=sys.stderr)
    metrics = run_metrics(log, robot_radius_m=args.robot_radius)
    if args.plot:
        from wolfnav.report.plot import plot_run
        plot_run(log, args.plot, metrics)
    if args.json:
        print(json.dumps(metrics))
        return 0
    print(f"{args.log}")
    for k, v in metrics.items():
        if k not in ("topics", "log"):
            print(_line(k, v))
    print("  topics:")
    for key, s in metrics["topics"].items():
        rate = "-" if s["rate_hz"] is None else f"{s['rate_hz']:.1f} Hz"
        rejected = f"  ({s['rejected']} rejected: the bus would have dropped them)" if s["rejected"] else ""
        print(f"    {key:<20} {s['count']:>7}  {rate:>10}  {s['type']}{rejected}")
    if args.plot:
        print(f"  plot written to {args.plot}")
    return 0
