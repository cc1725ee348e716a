"""A user's own controller, nothing of wolfnav in it: zenoh and rosbags' serializer only.
Go to the goal, turning toward it; stop when the scan sees something close ahead."""
import json, math, os, threading
import zenoh, zenoh.ext
from rosbags.typesys import Stores, get_typestore

ts = get_typestore(Stores.ROS2_HUMBLE)
Twist, TwistStamped, Vector3 = (ts.types[f"geometry_msgs/msg/{n}"] for n in ("Twist", "TwistStamped", "Vector3"))
state = {"pose": None, "goal": None}

def on_odom(sample):
    p = ts.deserialize_cdr(sample.payload.to_bytes(), "nav_msgs/msg/Odometry").pose.pose
    state["pose"] = (p.position.x, p.position.y, 2 * math.atan2(p.orientation.z, p.orientation.w))

def on_goal(sample):
    p = ts.deserialize_cdr(sample.payload.to_bytes(), "geometry_msgs/msg/PoseStamped").pose.position
    state["goal"] = (p.x, p.y)

def on_scan(sample):
    scan = ts.deserialize_cdr(sample.payload.to_bytes(), "sensor_msgs/msg/LaserScan")
    v = w = 0.0
    if state["pose"] and state["goal"]:
        x, y, yaw = state["pose"]
        gx, gy = state["goal"]
        err = math.remainder(math.atan2(gy - y, gx - x) - yaw, math.tau)
        ahead = [r for i, r in enumerate(scan.ranges)  # beams within 30 degrees of straight ahead
                 if abs(scan.angle_min + i * scan.angle_increment) < 0.5 and scan.range_min < r < scan.range_max]
        if math.hypot(gx - x, gy - y) > 0.1 and min(ahead, default=9.0) > 0.4:
            v, w = 0.4 * max(0.0, math.cos(err)), max(-1.0, min(1.0, 2.0 * err))
    # Stamped with the scan it answers: that is how a lockstep sim knows the tick is answered.
    cmd = TwistStamped(scan.header, Twist(Vector3(v, 0.0, 0.0), Vector3(0.0, 0.0, w)))
    cmd.header.frame_id = "base_link"
    pub.put(bytes(ts.serialize_cdr(cmd, "geometry_msgs/msg/TwistStamped")))

conf = zenoh.Config()
conf.insert_json5("mode", '"client"')
conf.insert_json5("connect/endpoints", json.dumps(os.environ["WOLFNAV_CONNECT"].split(",")))
with zenoh.open(conf) as session:
    pub = session.declare_publisher("cmd_vel")
    subs = [session.declare_subscriber("odom", on_odom), session.declare_subscriber("scan", on_scan),
            zenoh.ext.declare_advanced_subscriber(session, "goal_pose", on_goal,  # latched: its last one
                                                  history=zenoh.ext.HistoryConfig(detect_late_publishers=True))]
    token = session.liveliness().declare_token("wolfnav/alive/controller")  # "I am up"
    try:
        threading.Event().wait()
    except KeyboardInterrupt:  # how the test stops it
        pass
