"""`wolfnav scenarios`: the packaged scenarios (wolfnav.sim2d.scenarios_cli) and
`wolfnav scenarios generate KIND --seed N [--count K] [--out DIR] [--difficulty D]`.

It lives in wolfnav.bench so that the sim, the planner and the controller never import the generators.
"""
from __future__ import annotations

import argparse

from wolfnav.bench import worlds
from wolfnav.sim2d import scenarios_cli


def add_arguments(p: argparse.ArgumentParser) -> None:
    scenarios_cli.add_arguments(p)
    sub = p.add_subparsers(dest="action", metavar="generate")
    kinds = "\n".join(f"  {k:<9} {h}" for k, h in worlds.KIND_HELP.items())
    g = sub.add_parser(
        "generate", help="write seeded, path-checked worlds for `wolfnav bench nav`",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Write seeded scenario files, each loaded by the scenario loader and with an exactly "
                    "checked path for the robot, whose length goes into [meta] shortest_path_m. The same "
                    "kind, seed and difficulty give the same bytes.",
        epilog=f"kinds (difficulty D in [0, 1]):\n{kinds}")
    g.add_argument("kind", metavar="KIND", choices=worlds.KINDS, help=f"one of {', '.join(worlds.KINDS)}")
    g.add_argument("--seed", type=int, required=True, help="the first world's seed")
    g.add_argument("--count", type=int, default=1, help="worlds seed .. seed+count-1 (default 1)")
    g.add_argument("--out", default="logs/worlds", help="folder for <kind>-<seed>.toml (default logs/worlds)")
    g.add_argument("--difficulty", type=float, default=0.5, metavar="D", help="0 easy .. 1 hard (default 0.5)")


def main(args: argparse.Namespace) -> int:
    if args.action != "generate":
        return scenarios_cli.main(args)
    for path in worlds.write_worlds(args.kind, args.seed, args.count, args.out, args.difficulty):
        print(path)
    return 0
