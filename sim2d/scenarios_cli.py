"""`wolfnav scenarios`: the packaged scenarios and their descriptions."""
from __future__ import annotations

import argparse
import json

from wolfnav.world.scenario import DEFAULT_SCENARIO, list_scenarios, scenario_path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true",
                   help='one JSON array on stdout: [{"name", "description", "path", "default"}, ...]')


def main(args: argparse.Namespace) -> int:
    rows = list_scenarios()
    if args.json:
        print(json.dumps([{"name": n, "description": d, "path": str(scenario_path(n)), "default": n == DEFAULT_SCENARIO}
                          for n, d in rows]))
        return 0
    width = max((len(n) for n, _ in rows), default=0)
    for n, d in rows:
        mark = " (default)" if n == DEFAULT_SCENARIO else ""
        print(f"{n:<{width}}  {d}{mark}")
    return 0
