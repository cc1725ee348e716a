"""wolfnav.schemas.validate: the semantic checks every decoded bus message passes (issue 18)."""
import math

import numpy as np
import pytest

from wolfnav import topics
from wolfnav.bus.probe import sample_message
from wolfnav.schemas import codec, validate
from wolfnav.schemas import messages as m
from wolfnav.sim2d.handler import SimHandler
from wolfnav.world.scenario import load_scenario
from wolfnav.sim2d.world import Sim


def rejected(typename: str, msg) -> str:
    """The reason validate.decode gives for msg sent as bytes ('' when it passes)."""
    try:
        validate.decode(typename, codec.encode(typename, msg))
    except validate.InvalidMessage as exc:
        return str(exc)
    return ""


@pytest.mark.parametrize("key", list(topics.TOPICS))
def test_the_sample_of_every_key_passes(key):
    assert rejected(topics.type_of(key), sample_message(key, 3)) == ""


def test_everything_the_sim_publishes_passes():
    h = SimHandler(Sim(load_scenario("paper-dyn-2")), lockstep=False)
    out = h.start()
    for _ in range(30):
        out += h.step()
    assert {k for k, _ in out} >= {"odom", "scan", "sim/obstacles", "sim/status", "clock"}
    for key, msg in out:
        assert rejected(topics.type_of(key), msg) == "", key


def grid(w=60, h=40, res=0.05, origin=(-1.0, -1.0)):
    return m.occupancy_grid(0.0, np.zeros((h, w), np.int8), res, origin)


def test_an_occupancy_grid_whose_size_disagrees_with_its_data_is_rejected():
    g = grid()
    g.info.width = 61  # item 1: 61 x 40 cells announced, 60 x 40 sent
    assert "61 x 40 = 2440 cells, but data has 2400" in rejected("nav_msgs/msg/OccupancyGrid", g)


@pytest.mark.parametrize("change, words", [
    (dict(res=0.0), "resolution"), (dict(res=1e-6), "resolution"),
    (dict(origin=(2e4, 0.0)), "world limit"), (dict(res=50.0, w=400, h=2), "reaches"),
])
def test_occupancy_grid_resolution_and_extent_are_checked(change, words):
    assert words in rejected("nav_msgs/msg/OccupancyGrid", grid(**change))


def test_occupancy_grid_cells_and_size_are_bounded():
    g = grid()
    g.data[5] = -7
    assert "-7" in rejected("nav_msgs/msg/OccupancyGrid", g)
    big = m.occupancy_grid(0.0, np.zeros((1, 1), np.int8), 0.05, (0.0, 0.0))
    big.info.width, big.info.height = 5001, 5000
    big.data = np.zeros(5001 * 5000, np.int8)
    assert f"more than {validate.MAX_GRID_CELLS}" in rejected("nav_msgs/msg/OccupancyGrid", big)


@pytest.mark.parametrize("far", [1e9, 1e6, 2e4])
def test_a_path_node_beyond_the_world_limit_is_rejected(far):
    # item 2: a controller would resample a 1e9 m segment at 5 cm into 2e10 points (211 GiB)
    why = rejected("nav_msgs/msg/Path", m.path(0.0, [[0, 0], [far, 0], [10, 10]]))
    assert "poses[1].pose.position.x" in why and "world limit" in why


def test_a_path_zigzagging_inside_the_limit_is_bounded_in_length():
    xy = [[-9000.0, 0.0], [9000.0, 0.0]] * 3
    assert "long" in rejected("nav_msgs/msg/Path", m.path(0.0, xy))


def test_goals_and_odometry_far_away_or_too_fast_are_rejected():
    assert "world limit" in rejected("geometry_msgs/msg/PoseStamped", m.pose_stamped(0.0, 1e7, 0.0))
    assert "world limit" in rejected("nav_msgs/msg/Odometry", m.odometry(0.0, 0.0, -1e5, 0.0, 0.0, 0.0))
    assert "m/s" in rejected("nav_msgs/msg/Odometry", m.odometry(0.0, 0.0, 0.0, 0.0, 1e3, 0.0))
    assert "rad/s" in rejected("geometry_msgs/msg/TwistStamped", m.twist_stamped(0.0, 0.5, 1e4))


def scan(n=360, inc=2 * math.pi / 360, **fields):
    s = m.laser_scan(0.0, np.full(n, 2.0, np.float32), -math.pi, inc, 0.05, 8.0, 0.1)
    for k, v in fields.items():
        setattr(s, k, v)
    return s


@pytest.mark.parametrize("fields, words", [
    (dict(angle_max=3.0), "angle_max"),
    (dict(intensities=np.ones(10, np.float32)), "intensities"),
    (dict(range_min=5.0, range_max=1.0), "range_min"),
    (dict(angle_increment=0.0), "angle_increment is 0"),
])
def test_laser_scan_sizes_and_angles_must_agree(fields, words):
    assert words in rejected("sensor_msgs/msg/LaserScan", scan(**fields))


def test_a_scan_of_more_than_a_turn_or_too_many_beams_is_rejected():
    assert "more than a turn" in rejected("sensor_msgs/msg/LaserScan", scan(n=720, angle_max=-math.pi + 719 * 2 * math.pi / 360))
    assert "ranges is more than" in rejected("sensor_msgs/msg/LaserScan", scan(n=validate.MAX_BEAMS + 1, inc=1e-5))


def test_a_scan_whose_driver_rounds_angle_max_passes():
    s = scan()
    s.angle_max = math.pi  # the last beam is at pi - increment: off by one increment
    assert rejected("sensor_msgs/msg/LaserScan", s) == ""


def test_non_finite_values_still_fail_as_before_and_invalid_is_a_decode_error():
    bad = m.pose_stamped(0.0, math.inf, math.nan)
    with pytest.raises(codec.DecodeError, match="non-finite"):
        validate.decode("geometry_msgs/msg/PoseStamped", codec.encode("geometry_msgs/msg/PoseStamped", bad))
    assert issubclass(validate.InvalidMessage, codec.DecodeError)
