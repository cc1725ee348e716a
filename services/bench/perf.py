"""`wolfnav bench perf`: every performance part in one table, with the machine and JSON."""
from __future__ import annotations

import argparse
import importlib
import pkgutil

import wolfnav.bench as bench_pkg
from wolfnav.bench.report import print_table, write_json, machine_info

COLUMNS = ["part", "metric", "median", "p99", "value", "unit", "target", "note"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="fewer samples (for tests)")
    p.add_argument("--only", action="append", default=[], metavar="PART",
                   help="run only these parts (e.g. codec, bus, sim, plan, control, recorder, e2e, wall)")
    p.add_argument("--out", default="logs/bench", help="folder for the JSON (default logs/bench)")


def parts() -> list[str]:
    return sorted(m.name[5:] for m in pkgutil.iter_modules(bench_pkg.__path__) if m.name.startswith("perf_"))


def main(args: argparse.Namespace) -> int:
    rows: list[dict] = []
    chosen = [p for p in parts() if not args.only or p in args.only]
    for part in chosen:
        module = importlib.import_module(f"wolfnav.bench.perf_{part}")
        for row in module.measure(quick=args.quick):
            rows.append({"part": part, **row})
    m = machine_info()
    print_table(rows, COLUMNS, title=f"wolfnav bench perf on {m['cpu']} ({m['cores']} cores), Python {m['python']}")
    path = write_json("perf", {"rows": rows}, args.out)
    print(f"written {path}")
    return 0
