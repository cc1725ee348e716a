"""The map server's logic without the bus: pick the map source, turn the Grid into messages.

    grid = load_grid(scenario="paper-s2")            # or load_grid(map_yaml="site.yaml")
    for key, msg in map_messages(grid, source="paper-s2"):
        publishers[key].put(msg)                      # "map" (latched), then "rosout"

The map has no input messages: it is published once, latched, and late joiners get it from the
publisher's cache. Its stamps are t = 0 (the map is static; the map server keeps no clock).
"""
from __future__ import annotations

from dataclasses import dataclass

from wolfnav.schemas import messages as m
from wolfnav.errors import InputError
from wolfnav.params import param
from wolfnav.mapgrid import Grid
from wolfnav.mapserver.raster import rasterize
from wolfnav.mapserver.rosmap import load_map
from wolfnav.world.scenario import DEFAULT_SCENARIO, load_scenario

FRAME = "odom"
INFO = 20  # rcl_interfaces/Log level


@dataclass(frozen=True)
class MapserverParams:
    """The map server's section of a parameters file (docs/interfaces.md §8)."""

    resolution_m: float = param(0.05, "cell size of a rasterized scenario (a ROS map keeps its own)",
                                min=0.001, max=100.0)


def load_grid(scenario: str | None = None, map_yaml: str | None = None, resolution_m: float = 0.05) -> Grid:
    """The scenario's static obstacles rasterized at resolution_m, or a ROS map_server map as it is
    (its own resolution). Neither: the default scenario. Both: InputError."""
    if scenario and map_yaml:
        raise InputError("give a SCENARIO or --map, not both", field="--map")
    if map_yaml:
        return load_map(map_yaml)
    return rasterize(load_scenario(scenario or DEFAULT_SCENARIO), resolution_m)


def map_messages(grid: Grid, source: str = "", name: str = "mapserver", t_s: float = 0.0) -> list:
    """[("map", OccupancyGrid), ("rosout", Log)] for one publication of `grid`."""
    msg = m.occupancy_grid(t_s, grid.data, grid.resolution_m, grid.origin, FRAME)
    text = (f"map {grid.width} x {grid.height} cells at {grid.resolution_m:g} m, origin "
            f"({grid.origin[0]:g}, {grid.origin[1]:g})" + (f" from {source}" if source else ""))
    return [("map", msg), ("rosout", m.log(t_s, name, text, INFO))]


__all__ = ["MapserverParams", "load_grid", "map_messages"]
