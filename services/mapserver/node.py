"""`wolfnav mapserver [SCENARIO] [--map FILE.yaml]`: publishes the static map once, latched.

A thin node over services/mapserver/handler.py: the map is loaded (bad input: InputError, exit 2)
before the session opens, published once on `map` (late joiners get it from the latched
publisher's cache, no republishing), then the node idles until SIGINT/SIGTERM.
"""
from __future__ import annotations

import argparse
import logging

from wolfnav import topics
from wolfnav.bus.node import Node
from wolfnav.bus.service import add_service_arguments, run_service
from wolfnav.mapgrid import Grid
from wolfnav.mapserver.handler import MapserverParams, load_grid, map_messages
from wolfnav.params import add_params_argument, load_section, params_path
from wolfnav.world.scenario import DEFAULT_SCENARIO

SERVICE = "mapserver"
log = logging.getLogger("wolfnav.mapserver")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", nargs="?", metavar="SCENARIO",
                   help=f"scenario file or packaged name whose static obstacles make the map (default {DEFAULT_SCENARIO})")
    p.add_argument("--map", metavar="FILE.yaml", help="a ROS map_server map (YAML beside its PGM/PNG) instead")
    p.add_argument("--resolution", type=float, metavar="M",
                   help="cell size in m for a rasterized scenario (default the mapserver section's, 0.05)")
    add_params_argument(p)
    add_service_arguments(p)


def main(args: argparse.Namespace) -> int:
    resolution = load_section(params_path(args), SERVICE, MapserverParams()).resolution_m
    grid = load_grid(args.scenario, args.map, resolution if args.resolution is None else args.resolution)
    source = args.map or args.scenario or DEFAULT_SCENARIO
    return run_service("mapserver", args, lambda node: serve(node, grid, source))


def serve(node: Node, grid: Grid, source: str = "") -> int:
    pubs = {key: node.publisher(key) for key in topics.publishes("mapserver")}
    for key, msg in map_messages(grid, source):
        if key == "rosout":
            log.info(msg.msg)
        pubs[key].put(msg)
    while not node.stop.wait(0.5):
        pass
    return 0
