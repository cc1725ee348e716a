"""A user's own controller, nothing of wolfnav in it: zenoh, rosbags' serializer and numpy only.
Follow the planner's path (a carrot 0.6 m ahead on it); slow down, and stop, before anything close
ahead in the scan."""
import json, math, os, threading
import numpy as np
import zenoh, zenoh.ext
from rosbags.typesys import Stores, get_typestore

ts = get_typestore(Stores.ROS2_HUMBLE)
Twist, TwistStamped, Vector3 = (ts.types[f"geometry_msgs/msg/{n}"] for n in ("Twist", "TwistStamped", "Vector3"))
state = {"pose": None, "goal": None, "plan": None}  # plan: [points every 5 cm along it, progress]

def on_odom(sample):
    p = ts.deserialize_cdr(sample.payload.to_bytes(), "nav_msgs/msg/Odometry").pose.pose
    state["pose"] = (p.position.x, p.position.y, 2 * math.atan2(p.orientation.z, p.orientation.w))

def on_goal(sample):
    p = ts.deserialize_cdr(sample.payload.to_bytes(), "geometry_msgs/msg/PoseStamped").pose.position
    state["goal"] = (p.x, p.y)

def on_plan(sample):
    poses = ts.deserialize_cdr(sample.payload.to_bytes(), "nav_msgs/msg/Path").poses
    xy = np.array([(p.pose.position.x, p.pose.position.y) for p in poses])
    if len(xy):
        s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]
        at = np.r_[np.arange(0.0, s[-1], 0.05), s[-1]]
        state["plan"] = [np.c_[np.interp(at, s, xy[:, 0]), np.interp(at, s, xy[:, 1])], 0]

def on_scan(sample):
    scan = ts.deserialize_cdr(sample.payload.to_bytes(), "sensor_msgs/msg/LaserScan")
    v = w = 0.0
    if state["pose"] and state["goal"] and state["plan"]:
        (x, y, yaw), (gx, gy), plan = state["pose"], state["goal"], state["plan"]
        path = plan[0][plan[1]:]
        d = np.hypot(*(path - (x, y)).T)
        k = int(np.argmin(d))  # the nearest point of the path, never going back along it
        plan[1] += k
        far = np.nonzero(d[k:] > 0.6)[0]
        cx, cy = path[k + far[0]] if far.size else path[-1]  # the carrot
        err = math.remainder(math.atan2(cy - y, cx - x) - yaw, math.tau)
        r = scan.ranges  # a numpy array, as rosbags gives arrays of numbers
        angles = scan.angle_min + scan.angle_increment * np.arange(len(r))
        ahead = r[(np.abs(angles) < 0.5) & (r > scan.range_min) & (r < scan.range_max)]  # +-30 degrees
        slow = float(np.clip((ahead.min(initial=9.0) - 0.35) / 0.5, 0.0, 1.0))  # 1 beyond 0.85 m, 0 at 0.35 m
        to_goal = math.hypot(gx - x, gy - y)
        if to_goal > 0.1:
            v, w = min(0.5 * max(0.0, math.cos(err)) * slow, to_goal), float(np.clip(2.0 * err, -0.5, 0.5))
    # Stamped with the scan it answers: that is how a lockstep sim knows the tick is answered.
    cmd = TwistStamped(scan.header, Twist(Vector3(v, 0.0, 0.0), Vector3(0.0, 0.0, w)))
    cmd.header.frame_id = "base_link"
    pub.put(bytes(ts.serialize_cdr(cmd, "geometry_msgs/msg/TwistStamped")))

conf = zenoh.Config()
conf.insert_json5("mode", '"client"')
conf.insert_json5("connect/endpoints", json.dumps(os.environ["WOLFNAV_CONNECT"].split(",")))
with zenoh.open(conf) as session:
    pub = session.declare_publisher("cmd_vel")
    late = zenoh.ext.HistoryConfig(detect_late_publishers=True)  # latched keys: their last one too
    subs = [session.declare_subscriber("odom", on_odom), session.declare_subscriber("scan", on_scan),
            zenoh.ext.declare_advanced_subscriber(session, "plan", on_plan, history=late),
            zenoh.ext.declare_advanced_subscriber(session, "goal_pose", on_goal, history=late)]
    token = session.liveliness().declare_token("wolfnav/alive/controller")  # "I am up"
    try:
        threading.Event().wait()
    except KeyboardInterrupt:  # how the test stops it
        pass
