"""BusClient on its own, as a test that starts single processes uses it: the plugin's wolfnav_bus on
wolfnav_router, a spawned map server, and a second client that joins late."""
import pytest

from wolfnav.schemas import messages as m
from wolfnav.testing import BusClient
from tests.procs import spawn, stop

pytestmark = pytest.mark.process


def test_liveliness_latched_reads_and_what_a_timed_out_wait_says(wolfnav_router, wolfnav_bus):
    proc = spawn(["mapserver", "paper-s1", "--resolution", "0.1"], wolfnav_router)
    try:
        wolfnav_bus.wait_alive("mapserver", timeout_s=20)
        grid = wolfnav_bus.latest("map")  # published before anyone here subscribed it: the cache
        assert (grid.info.width, grid.info.height) == (120, 120)
        wolfnav_bus.publish("goal_pose", m.pose_stamped(0.0, 4.0, 5.0))
        with BusClient(wolfnav_router) as late:  # joins after both latched keys were published
            goal = late.latest("goal_pose")
            assert (goal.pose.position.x, goal.pose.position.y) == (4.0, 5.0)
            assert late.latest("map").info.width == 120 and late.count("map") == 1
            with pytest.raises(TimeoutError, match=r"^not within 0\.2 s: 1 'map' messages came, none "
                                                   r"matching; the last one: nav_msgs__msg__OccupancyGrid"):
                late.wait_for("map", lambda g: g.info.width == 1, timeout_s=0.2)
            with pytest.raises(TimeoutError, match=r"^not within 0\.2 s: 0 'cmd_vel' messages came, none at all$"):
                late.wait_for("cmd_vel", timeout_s=0.2)
            with pytest.raises(TimeoutError, match=r"^no liveliness token within 0\.2 s from planner$"):
                late.wait_alive("mapserver", "planner", timeout_s=0.2)
            with pytest.raises(KeyError, match="'nope' is not a wolfnav bus key"):
                late.subscribe("nope")
    finally:
        assert stop(proc) == 0
