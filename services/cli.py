"""The `wolfnav` command. Each subcommand lives in its own module, imported only when used,
so `wolfnav --help` and `wolfnav plan ...` do not pay for rerun or pymunk.

A subcommand module provides `add_arguments(parser)` and `main(args) -> int`.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from wolfnav.errors import InputError, JobFailed

# name -> (module, one-line help). The order is the order of `wolfnav --help`.
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("wolfnav.launcher.cli", "start every service, drive the robot to the goal, print a summary"),
    "compose": ("wolfnav.launcher.compose", "write a docker compose file from a process graph"),
    "plan": ("wolfnav.planner.plan_cli", "one offline global plan on a scenario's static map (no bus)"),
    "replay": ("wolfnav.replay.cli", "publish a recording back onto the bus with its original timing"),
    "report": ("wolfnav.report.cli", "metrics of a run from its recording alone"),
    "view": ("wolfnav.viz.view_cli", "convert a recording to a Rerun recording, or open the viewer"),
    "bench": ("wolfnav.bench.cli", "reproduction and performance suites"),
    "goal": ("wolfnav.launcher.goal", "publish a goal_pose (from a scenario or --x/--y) and hold it for late joiners"),
    "params": ("wolfnav.params_cli", "print every service's parameters with units and sources (`dump [SERVICE]`)"),
    "scenarios": ("wolfnav.bench.scenarios_cli", "list packaged scenarios; `generate` makes new worlds"),
    "sim": ("wolfnav.sim2d.node", "service: the pymunk world, robot base and lidar"),
    "mapserver": ("wolfnav.mapserver.node", "service: publishes the static map"),
    "planner": ("wolfnav.planner.node", "service: GSGWO/GWO/PSO global planner"),
    "controller": ("wolfnav.controller.node", "service: IDWA/DWA local controller"),
    "recorder": ("wolfnav.recorder.node", "service: writes every message to MCAP"),
    "viz": ("wolfnav.viz.node", "service: live Rerun visualisation"),
    "router": ("wolfnav.bus.router", "service: a zenoh router for multi-host setups"),
}


def _top_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="wolfnav",
        description="wolfnav: GSGWO + IDWA robot navigation over Eclipse Zenoh.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="commands:\n" + "\n".join(f"  {n:<11} {h}" for n, (_, h) in COMMANDS.items())
        + "\n\nRun `wolfnav COMMAND --help` for a command's options.",
    )
    p.add_argument("command", nargs="?", help="one of the commands below")
    p.add_argument("-V", "--version", action="store_true", help="print the version and exit")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ("-V", "--version"):
        from wolfnav import __version__
        print(f"wolfnav {__version__}")
        return 0
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in COMMANDS:
        parser = _top_parser()
        if argv and argv[0] not in ("-h", "--help"):
            parser.print_usage(sys.stderr)
            print(f"wolfnav: error: unknown command {argv[0]!r}", file=sys.stderr)
            return 2
        parser.print_help()
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    module_name, help_text = COMMANDS[name]
    parser = argparse.ArgumentParser(prog=f"wolfnav {name}", description=help_text)
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name is None or not module_name.startswith(exc.name):
            raise
        module = None
    if module is None:
        parser.parse_args(rest)  # answers --help
        print(f"wolfnav {name}: not built yet", file=sys.stderr)
        return 2
    module.add_arguments(parser)
    args = parser.parse_args(rest)  # exits 2 on usage errors, as argparse does
    try:
        return int(module.main(args) or 0)
    except InputError as exc:
        print(f"wolfnav {name}: error: {exc}", file=sys.stderr)
        return 2
    except JobFailed as exc:
        print(f"wolfnav {name}: failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0
    except BrokenPipeError:  # `wolfnav report LOG | head`: the reader left, nothing is wrong
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
