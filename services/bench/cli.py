"""`wolfnav bench SUITE`: reproduction suites (functions, planning, dynamic) and `perf`.

A suite is a module `wolfnav.bench.<suite>` with `add_arguments(parser)` and
`main(args) -> int`. The perf suite gathers parts: modules `wolfnav.bench.perf_<part>` each with
`measure(quick: bool) -> list[dict]` (rows: name, value, unit, and median/p99 where they apply).
"""
from __future__ import annotations

import argparse
import importlib

SUITES = {
    "functions": "Table 3: GWO, GWO1, GWO2, GSGWO, PSO on the seven benchmark functions",
    "planning": "Table 5: GSGWO, GWO, PSO path planning on paper-s1 against the exact shortest path; or plan many "
                "worlds (DIR, --suite, --generate): feasibility by an exact check, length to the shortest, plan time",
    "dynamic": "Sec. 7.2: DWA against the fusion with 1 to 6 moving obstacles (Fig. 9, 10)",
    "chaos": "issue 18: runs under random kills, stops, garbage floods, far goals and bad maps",
    "nav": "navigation over many worlds (packaged, a folder, BARN, generated): success, contacts, SPL, BARN score",
    "perf": "performance: codec, bus, sim, planner, controller, recorder, end to end",
    "scaling": "how the plan, the control step, the simulator, the recorder, scan to cmd_vel and a lockstep run grow with the work (PNG, JSON)",
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="suite", required=True, metavar="SUITE")
    for name, help_text in SUITES.items():
        sp = sub.add_parser(name, help=help_text, description=help_text)
        try:
            module = importlib.import_module(f"wolfnav.bench.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"wolfnav.bench.{name}":
                raise
            sp.set_defaults(_module=None)
            continue
        module.add_arguments(sp)
        sp.set_defaults(_module=module)


def main(args: argparse.Namespace) -> int:
    if args._module is None:
        print(f"wolfnav bench {args.suite}: not built yet")
        return 2
    return int(args._module.main(args) or 0)
