"""A service loop survives any exception from its handler for one message (issue 18): the
exception is logged with the key, counted per key in node.handler_errors, the message dropped,
and the next message is handled. Real sessions on loopback, each service's own serve loop."""
from __future__ import annotations

import threading

import pytest

from wolfnav.controller import node as controller_node
from wolfnav.planner import node as planner_node
from wolfnav.schemas import messages as m

pytestmark = pytest.mark.process


class Boom:
    """A handler whose first message raises (as a bug would) and which records the others."""

    lockstep = False
    waiting_plan = None
    awaiting_replan = None
    waiting_for_map = False  # the planner's loop asks for the map again while this holds

    def __init__(self):
        self.seen: list[float] = []
        self.got_second = threading.Event()

    def has_odom_at(self, stamp) -> bool:
        return True

    def handle(self, key, msg):
        if not self.seen:
            self.seen.append(-1.0)
            raise RuntimeError("a handler bug")
        self.seen.append(m.to_sec(msg.header.stamp))
        self.got_second.set()
        return []


@pytest.mark.parametrize("service, serve", [("planner", planner_node.serve),
                                            ("controller", controller_node.serve)])
def test_the_serve_loop_goes_on_after_a_handler_exception(bus, service, serve, caplog):
    # no token until serve has subscribed (serve declares it): waiting on a token declared at
    # construction let the test publish before the loop listened, and the latched goal_pose's
    # history then held only the second message (seen under busy loops)
    node = bus(service, token=False)
    handler = Boom()
    result: dict = {}

    def run() -> None:
        try:
            result["rc"] = serve(node, handler)
        except BaseException as exc:  # on main the exception left the loop: the service died
            result["exc"] = exc

    loop = threading.Thread(target=run, daemon=True)
    loop.start()
    test = bus("test", strict=False)
    goal = test.publisher("goal_pose")
    assert not test.wait_for([service], timeout_s=15)
    goal.put(m.pose_stamped(1.0, 2.0, 3.0))
    goal.put(m.pose_stamped(2.0, 2.0, 3.0))
    try:
        assert handler.got_second.wait(10.0), f"the second message never reached the handler: {result}"
        assert handler.seen == [-1.0, 2.0]
        assert node.handler_errors["goal_pose"] == 1
        assert loop.is_alive()
        assert any("goal_pose" in r.getMessage() and "a handler bug" in r.getMessage() for r in caplog.records)
    finally:
        node.stop.set()
        loop.join(5.0)
    assert result.get("rc") == 0
