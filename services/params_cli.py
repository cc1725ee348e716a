"""`wolfnav params dump [SERVICE]`: the parameters of every service, as a file to start from.

    wolfnav params dump > wolfnav.yaml           # every section at its defaults, units and sources as comments
    wolfnav params dump controller               # one section
    wolfnav params dump --params my.yaml         # the file checked and resolved over the defaults
    wolfnav params dump --scenario paper-s1      # ... over that scenario's robot

This module is the one table of which dataclass makes which section (wolfnav.params does the
rest, generically); `resolve` is what the recorder writes into a recording's metadata.
"""
from __future__ import annotations

import argparse
import sys

from wolfnav import params

HEADER = """wolfnav parameters (docs/interfaces.md §8), in Nav2's layout: <service>: ros__parameters: ...
Written by `wolfnav params dump`; give it to any service or to `wolfnav run` with --params FILE.
A file needs only the values it changes; an unknown key is an error. Units in [brackets]."""


def defaults() -> dict[str, tuple[object, tuple[str, ...]]]:
    """{section: (its default instance, the fields it leaves to the robot section)}, in file order."""
    from wolfnav.controller.config import PARAMS_SKIP as CONTROLLER_SKIP, ControllerConfig
    from wolfnav.mapserver.handler import MapserverParams
    from wolfnav.planner.core import PARAMS_SKIP as PLANNER_SKIP, PlannerConfig
    from wolfnav.recorder.core import RecorderParams
    from wolfnav.sim2d.params import SimParams
    from wolfnav.world.robot import RobotDescription

    table = {
        "robot": (RobotDescription(), ()),
        "controller": (ControllerConfig(), CONTROLLER_SKIP),
        "planner": (PlannerConfig(), PLANNER_SKIP),
        "sim": (SimParams(), ()),
        "mapserver": (MapserverParams(), ()),
        "recorder": (RecorderParams(), ()),
    }
    assert tuple(table) == params.SECTIONS
    return table


def resolve(path: str | None = None, scenario: str | None = None) -> dict[str, tuple[object, tuple[str, ...]]]:
    """Every section: the defaults, the scenario's robot and lidar over the robot section, the
    file over all. InputError (file and field path) on anything the file gets wrong."""
    from wolfnav.world.robot import RobotDescription

    table = defaults()
    if scenario:
        from wolfnav.world.scenario import load_scenario

        sc = load_scenario(scenario)
        table["robot"] = (RobotDescription.of(sc.robot, sc.lidar), ())
    given = params.read_file(path) if path else {}
    return {name: (params.overlay(base, given[name], name, str(path), skip) if name in given else base, skip)
            for name, (base, skip) in table.items()}


def resolved_yaml(path: str | None = None, scenario: str | None = None, only: str | None = None) -> str:
    table = resolve(path, scenario)
    if only:
        table = {only: table[only]}
    return params.dump_yaml(table, HEADER)


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    d = sub.add_parser("dump", help="print the parameters (defaults, or a file resolved over them) as YAML")
    d.add_argument("service", nargs="?", choices=params.SECTIONS, metavar="SERVICE",
                   help=f"one section: {', '.join(params.SECTIONS)} (default: all)")
    d.add_argument("--params", metavar="FILE", help="a parameters file to check and resolve over the defaults")
    d.add_argument("--scenario", metavar="SCENARIO", help="take the robot section from this scenario first")


def main(args: argparse.Namespace) -> int:
    sys.stdout.write(resolved_yaml(args.params, args.scenario, args.service))
    return 0
