"""The topic table is consistent: every subscription has a publisher of that key, every type decodes."""
from wolfnav.schemas import codec
from wolfnav import topics


def test_every_subscribed_key_has_a_publisher_of_the_same_type():
    for key, t in topics.TOPICS.items():
        assert t.subscribers, f"{key} has no subscriber"
        assert t.publishers, f"{key} is subscribed but nobody publishes it"
        codec.msg_class(t.type)  # the type exists in our codec


def test_contract_keys_and_types():
    contract = {
        "clock": "rosgraph_msgs/msg/Clock", "odom": "nav_msgs/msg/Odometry", "scan": "sensor_msgs/msg/LaserScan",
        "cmd_vel": "geometry_msgs/msg/TwistStamped", "map": "nav_msgs/msg/OccupancyGrid",
        "goal_pose": "geometry_msgs/msg/PoseStamped", "plan": "nav_msgs/msg/Path", "local_plan": "nav_msgs/msg/Path",
        "sim/obstacles": "visualization_msgs/msg/MarkerArray",
    }
    for key, typename in contract.items():
        assert topics.type_of(key) == typename
    assert {k for k, t in topics.TOPICS.items() if t.latched} >= {"map", "goal_pose", "plan"}


def test_services_only_name_known_services():
    for t in topics.TOPICS.values():
        assert (t.publishers | t.subscribers) <= set(topics.SERVICES)
    assert "sim" in topics.TOPICS["odom"].publishers and "controller" in topics.TOPICS["cmd_vel"].publishers
