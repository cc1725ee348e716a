"""Our codec against a second CDR implementation (mcap-ros2-support), and its strictness."""
import dataclasses
import math

import numpy as np
import pytest
from mcap_ros2._dynamic import generate_dynamic, serialize_dynamic

from wolfnav.schemas import codec, messages as m
from wolfnav import topics
from wolfnav.bus.probe import sample_message

ACCEPTANCE_TYPES = {
    "clock": "rosgraph_msgs/msg/Clock",
    "odom": "nav_msgs/msg/Odometry",
    "scan": "sensor_msgs/msg/LaserScan",
    "cmd_vel": "geometry_msgs/msg/TwistStamped",
    "map": "nav_msgs/msg/OccupancyGrid",
    "goal_pose": "geometry_msgs/msg/PoseStamped",
    "plan": "nav_msgs/msg/Path",
    "sim/obstacles": "visualization_msgs/msg/MarkerArray",
}


def assert_same(ours, theirs, path="msg"):
    """Field-by-field equality of a rosbags message and an mcap-ros2 SimpleNamespace."""
    if dataclasses.is_dataclass(ours):
        for f in dataclasses.fields(ours):
            if f.name.startswith("__") or f.name.isupper():  # constants
                continue
            assert_same(getattr(ours, f.name), getattr(theirs, f.name), f"{path}.{f.name}")
    elif isinstance(ours, np.ndarray):
        theirs = np.asarray(theirs, dtype=ours.dtype) if not isinstance(theirs, (bytes, bytearray)) else np.frombuffer(theirs, ours.dtype)
        assert ours.shape == theirs.shape, path
        assert np.array_equal(ours, theirs, equal_nan=ours.dtype.kind == "f"), path
    elif isinstance(ours, list):
        assert len(ours) == len(theirs), path
        for i, (a, b) in enumerate(zip(ours, theirs)):
            assert_same(a, b, f"{path}[{i}]")
    elif isinstance(ours, float):
        assert (math.isnan(ours) and math.isnan(theirs)) or ours == theirs, path
    else:
        assert ours == theirs, path


def _scan_360():
    rng = np.random.default_rng(1)
    r = rng.uniform(0.1, 7.9, 360).astype(np.float32)
    r[::11] = np.inf
    return m.laser_scan(12.3, r, -np.pi, 2 * np.pi / 360, 0.05, 8.0, 0.1)


@pytest.mark.parametrize("key", list(ACCEPTANCE_TYPES))
def test_ours_decodes_with_mcap_ros2(key):
    typename = ACCEPTANCE_TYPES[key]
    assert topics.type_of(key) == typename
    msg = _scan_360() if key == "scan" else sample_message(key, 7)
    data = codec.encode(typename, msg)
    assert data[:4] == b"\x00\x01\x00\x00"  # CDR little-endian encapsulation
    theirs = generate_dynamic(typename, codec.definition(typename))[typename](data)
    # float32 fields hold Python floats before encoding, so compare what both sides decode.
    assert_same(codec.decode(typename, data), theirs)
    assert theirs.header.stamp.sec == msg.header.stamp.sec if hasattr(msg, "header") else True


@pytest.mark.parametrize("key", list(ACCEPTANCE_TYPES))
def test_mcap_ros2_bytes_decode_with_ours(key):
    typename = ACCEPTANCE_TYPES[key]
    msg = _scan_360() if key == "scan" else sample_message(key, 4)
    theirs = generate_dynamic(typename, codec.definition(typename))[typename](codec.encode(typename, msg))
    data = serialize_dynamic(typename, codec.definition(typename))[typename](theirs)
    back = codec.decode(typename, bytes(data))
    assert_same(back, theirs)
    assert codec.encode(typename, back) == bytes(data)


def test_scan_values_and_numpy_arrays():
    msg = _scan_360()
    back = codec.decode("sensor_msgs/msg/LaserScan", codec.encode("sensor_msgs/msg/LaserScan", msg))
    assert isinstance(back.ranges, np.ndarray) and back.ranges.dtype == np.float32 and back.ranges.size == 360
    assert np.array_equal(back.ranges, msg.ranges)
    assert np.isinf(back.ranges[0])  # REP 117 +inf survives: allowed in ranges


def test_every_table_type_round_trips_and_has_a_ros2_definition():
    for key, t in topics.TOPICS.items():
        msg = sample_message(key, 2)
        assert codec.encode(t.type, codec.decode(t.type, codec.encode(t.type, msg))) == codec.encode(t.type, msg)
        text = codec.definition(t.type)
        if "Header header" in text:
            assert "builtin_interfaces/Time stamp" in text  # ROS 2 style, not ROS 1 `time stamp`


@pytest.mark.parametrize("key", list(topics.TOPICS))
def test_garbage_and_truncation_raise_decode_error(key):
    typename = topics.type_of(key)
    good = codec.encode(typename, sample_message(key, 1))
    rng = np.random.default_rng(0)
    for bad in (b"", b"\x00\x01\x00\x00", good[: len(good) // 2], good + b"\x00" * 16,
                bytes(rng.integers(0, 256, 64, dtype=np.uint8))):
        with pytest.raises(codec.DecodeError):
            codec.decode(typename, bad)


def test_wrong_type_is_rejected():
    scan = codec.encode("sensor_msgs/msg/LaserScan", _scan_360())
    with pytest.raises(codec.DecodeError):
        codec.decode("rosgraph_msgs/msg/Clock", scan)
    cmd = codec.encode("geometry_msgs/msg/TwistStamped", m.twist_stamped(1.0, 0.2, 0.0))
    with pytest.raises(codec.DecodeError):
        codec.decode("nav_msgs/msg/Odometry", cmd)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_where_finite_is_required(bad):
    cmd = m.twist_stamped(1.0, 0.2, 0.0)
    cmd.twist.angular.z = bad
    with pytest.raises(codec.DecodeError, match="twist.angular.z"):
        codec.decode("geometry_msgs/msg/TwistStamped", codec.encode("geometry_msgs/msg/TwistStamped", cmd))
    p = m.path(0.0, [[0, 0], [1, 1], [2, 2]])
    p.poses[2].pose.position.y = bad
    with pytest.raises(codec.DecodeError, match=r"poses\[2\]\.pose\.position\.y"):
        codec.decode("nav_msgs/msg/Path", codec.encode("nav_msgs/msg/Path", p))
    # ...but not in a scan's ranges, where REP 117 gives them meaning.
    s = _scan_360()
    s.ranges[3] = bad
    assert codec.decode("sensor_msgs/msg/LaserScan", codec.encode("sensor_msgs/msg/LaserScan", s)) is not None


def test_custom_types_registered():
    for typename in ("wolfnav_msgs/msg/PlannerStatus", "wolfnav_msgs/msg/ControllerStatus", "wolfnav_msgs/msg/SimStatus"):
        assert typename in codec.CUSTOM_TYPES
        assert codec.msg_class(typename).__msgtype__ == typename


def test_the_core_store_encodes_and_defines_every_topic_type_as_the_whole_jazzy_store_does():
    """The store starts with CORE_TYPES from a cache; its bytes and MCAP schemas must be those of
    rosbags' whole Jazzy store (plus our types)."""
    from wolfnav import topics

    full = codec._full_typestore()
    for t in topics.TOPICS.values():
        assert codec.definition(t.type) == full.generate_msgdef(t.type, ros_version=2)[0], t.type
        assert codec.TYPESTORE.hash_rihs01(t.type) == full.hash_rihs01(t.type), t.type
        msg = sample_message(t.key)
        assert codec.encode(t.type, msg) == bytes(full.serialize_cdr(msg, t.type, little_endian=True)), t.type


def test_a_jazzy_type_outside_the_core_set_is_added_on_first_use():
    imu = codec.msg_class("sensor_msgs/msg/Imu")
    assert "sensor_msgs/msg/Imu" in codec.TYPESTORE.fielddefs
    assert "MSG: geometry_msgs/Vector3" in codec.definition("sensor_msgs/msg/Imu")
    assert imu.__msgtype__ == "sensor_msgs/msg/Imu"
    assert "no_such_msgs/msg/Nothing" not in codec.TYPESTORE.fielddefs
    with pytest.raises(KeyError, match="unknown message type"):
        codec.msg_class("no_such_msgs/msg/Nothing")
