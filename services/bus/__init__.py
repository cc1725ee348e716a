"""The bus: zenoh sessions, typed publishers and subscribers over the codec, liveliness.

    from wolfnav.bus import BusOptions, Node, add_bus_arguments
"""
from wolfnav.bus.config import BusOptions, add_bus_arguments, DEFAULT_ROUTER
from wolfnav.bus.node import Node, Event, alive_key

__all__ = ["BusOptions", "add_bus_arguments", "DEFAULT_ROUTER", "Node", "Event", "alive_key"]
