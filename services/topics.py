"""The one table of bus keys: type, publishers, subscribers (docs/interfaces.md §3).

Keys are written nowhere else. A service asks this table what it may publish and subscribe; the
node refuses anything else, and a test checks that every subscribed key has a publisher.
`latched` keys keep their last sample for late joiners (zenoh advanced publisher cache).
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Topic:
    key: str
    type: str
    publishers: frozenset[str]
    subscribers: frozenset[str]
    latched: bool = False
    note: str = ""
    alt_types: tuple[str, ...] = ()  # other types the key may carry, chosen by a setting (cmd_vel)

    @property
    def types(self) -> tuple[str, ...]:
        """Every type the key may carry, the default first."""
        return (self.type, *self.alt_types)


def _t(key, type_, pubs, subs, latched=False, note="", alt_types=()):
    return Topic(key, type_, frozenset(pubs.split()), frozenset(subs.split()), latched, note, tuple(alt_types))


TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
TWIST = "geometry_msgs/msg/Twist"
# `--cmd-vel-type` (as Nav2's enable_stamped_cmd_vel): the word and the type cmd_vel then carries.
CMD_VEL_TYPES = {"twist_stamped": TWIST_STAMPED, "twist": TWIST}


# "recorder" and "viz" subscribe to everything through "**"; they are listed where they use a key.
TOPICS: dict[str, Topic] = {t.key: t for t in (
    _t("clock", "rosgraph_msgs/msg/Clock", "sim replay", "viz"),
    _t("odom", "nav_msgs/msg/Odometry", "sim replay", "planner controller launcher viz",
       note="ground truth pose, frame odom, child base_link"),
    _t("scan", "sensor_msgs/msg/LaserScan", "sim replay", "controller viz"),
    _t("cmd_vel", TWIST_STAMPED, "controller replay", "sim viz",
       note="stamp = the scan it answers; a plain Twist with --cmd-vel-type twist", alt_types=(TWIST,)),
    _t("tf", "tf2_msgs/msg/TFMessage", "sim replay", "viz",
       note="odom -> base_link at the odom rate, the odom pose"),
    _t("tf_static", "tf2_msgs/msg/TFMessage", "sim replay", "viz", latched=True,
       note="base_link -> laser, the lidar's mount"),
    _t("map", "nav_msgs/msg/OccupancyGrid", "mapserver replay", "planner viz", latched=True),
    _t("goal_pose", "geometry_msgs/msg/PoseStamped", "launcher replay goal", "planner controller sim viz", latched=True),
    _t("plan", "nav_msgs/msg/Path", "planner replay", "controller sim viz", latched=True),
    _t("local_plan", "nav_msgs/msg/Path", "controller replay", "viz", note="the chosen trajectory"),
    _t("sim/obstacles", "visualization_msgs/msg/MarkerArray", "sim replay", "viz",
       note="ground truth; marker id = obstacle index in the scenario"),
    _t("sim/status", "wolfnav_msgs/msg/SimStatus", "sim replay", "launcher viz",
       note="collisions, goal reached, lockstep misses"),
    _t("planner/status", "wolfnav_msgs/msg/PlannerStatus", "planner replay", "controller launcher viz", latched=True,
       note="answers every replan request with its stamp (the lockstep controller waits for it)"),
    _t("controller/status", "wolfnav_msgs/msg/ControllerStatus", "controller replay", "planner launcher viz",
       note="critic scores of the winner; replan requests"),
    _t("rosout", "rcl_interfaces/msg/Log", "launcher sim mapserver planner controller", "viz",
       note="events worth keeping in the log: restarts, plan failures"),
)}

SERVICES = ("sim", "mapserver", "planner", "controller", "recorder", "viz", "launcher", "replay", "router", "goal")


def topic(key: str) -> Topic:
    try:
        return TOPICS[key]
    except KeyError:
        raise KeyError(f"{key!r} is not a wolfnav bus key (see services/topics.py)") from None


def publishes(service: str) -> list[str]:
    return [k for k, t in TOPICS.items() if service in t.publishers]


def subscribes(service: str) -> list[str]:
    return [k for k, t in TOPICS.items() if service in t.subscribers]


def type_of(key: str, cmd_vel_type: str = "twist_stamped") -> str:
    """The type `key` carries; for cmd_vel the one `cmd_vel_type` (a CMD_VEL_TYPES word) names."""
    return CMD_VEL_TYPES[cmd_vel_type] if key == "cmd_vel" else topic(key).type
