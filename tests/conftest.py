import atexit

import pytest

from tests.procs import Router, kill_leftovers

atexit.register(kill_leftovers)  # an interrupted session (Ctrl-C, pytest-timeout) too


@pytest.fixture(autouse=True)
def _no_process_left_behind():
    """Whatever a test did, no process it spawned outlives it (tests/procs.LIVE)."""
    yield
    kill_leftovers()


@pytest.fixture
def router():
    """A router process on a free loopback port; yields its endpoint."""
    r = Router()
    try:
        yield r.endpoint
    finally:
        r.close()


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
