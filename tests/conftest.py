import pytest

# Leftover processes: the testing kit's pytest plugin (wolfnav.testing.plugin) kills what
# tests/procs.spawn started after every test, and its atexit hook at an interrupted session's end.


@pytest.fixture
def router(wolfnav_router):
    """A router process on a free loopback port; yields its endpoint (the kit's wolfnav_router)."""
    return wolfnav_router


@pytest.fixture
def bus(router):
    """Open test-side Nodes connected to the router; all closed at teardown.

    bus("controller") -> Node acting as that service (strict table rules),
    bus("test", strict=False) -> a Node free to use any key.
    bus("test", mode="client") -> one that reaches the others only through the router (see
    tests/controller/test_controller_node.py's fake_sim for why).
    """
    from wolfnav.bus import BusOptions, Node

    nodes = []

    def make(service: str, strict: bool = True, mode: str = "", **kw) -> Node:
        n = Node(service, BusOptions(connect=[router], mode=mode), strict=strict, **kw)
        nodes.append(n)
        return n

    yield make
    for n in reversed(nodes):
        n.close()
