import pytest

from tests.procs import Router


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
    """
    from wolfnav.bus import BusOptions, Node

    nodes = []

    def make(service: str, strict: bool = True, **kw) -> Node:
        n = Node(service, BusOptions(connect=[router]), strict=strict, **kw)
        nodes.append(n)
        return n

    yield make
    for n in reversed(nodes):
        n.close()
