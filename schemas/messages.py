"""Builders and readers for the bus messages, so services speak numpy and floats, not dataclasses.

Times are simulation seconds (float) on our side and builtin_interfaces/Time on the wire.
Poses are (x, y, yaw) in the plane; quaternions are yaw-only (z, w).
"""
from __future__ import annotations

import math
from typing import Iterable, Sequence

import numpy as np

from wolfnav.schemas.codec import msg_class

Time = msg_class("builtin_interfaces/msg/Time")
Duration = msg_class("builtin_interfaces/msg/Duration")
Header = msg_class("std_msgs/msg/Header")
ColorRGBA = msg_class("std_msgs/msg/ColorRGBA")
Clock = msg_class("rosgraph_msgs/msg/Clock")
Point = msg_class("geometry_msgs/msg/Point")
Quaternion = msg_class("geometry_msgs/msg/Quaternion")
Pose = msg_class("geometry_msgs/msg/Pose")
PoseStamped = msg_class("geometry_msgs/msg/PoseStamped")
PoseWithCovariance = msg_class("geometry_msgs/msg/PoseWithCovariance")
Twist = msg_class("geometry_msgs/msg/Twist")
TwistStamped = msg_class("geometry_msgs/msg/TwistStamped")
TwistWithCovariance = msg_class("geometry_msgs/msg/TwistWithCovariance")
Vector3 = msg_class("geometry_msgs/msg/Vector3")
Odometry = msg_class("nav_msgs/msg/Odometry")
Path = msg_class("nav_msgs/msg/Path")
OccupancyGrid = msg_class("nav_msgs/msg/OccupancyGrid")
MapMetaData = msg_class("nav_msgs/msg/MapMetaData")
LaserScan = msg_class("sensor_msgs/msg/LaserScan")
CompressedImage = msg_class("sensor_msgs/msg/CompressedImage")
Marker = msg_class("visualization_msgs/msg/Marker")
MarkerArray = msg_class("visualization_msgs/msg/MarkerArray")
MeshFile = msg_class("visualization_msgs/msg/MeshFile")
Log = msg_class("rcl_interfaces/msg/Log")
Transform = msg_class("geometry_msgs/msg/Transform")
TransformStamped = msg_class("geometry_msgs/msg/TransformStamped")
TFMessage = msg_class("tf2_msgs/msg/TFMessage")

_ZERO36 = np.zeros(36, dtype=np.float64)


# --- time -------------------------------------------------------------------------------------

def to_time(t_s: float) -> "Time":
    ns = int(round(t_s * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def to_sec(t: "Time") -> float:
    return t.sec + t.nanosec * 1e-9


def to_ns(t: "Time") -> int:
    return t.sec * 1_000_000_000 + t.nanosec


def header(t_s: float, frame_id: str = "odom") -> "Header":
    return Header(stamp=to_time(t_s), frame_id=frame_id)


def clock(t_s: float) -> "Clock":
    return Clock(clock=to_time(t_s))


# --- poses ------------------------------------------------------------------------------------

def yaw_quaternion(yaw: float) -> "Quaternion":
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def quaternion_yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose(x: float, y: float, yaw: float = 0.0) -> "Pose":
    return Pose(position=Point(x=float(x), y=float(y), z=0.0), orientation=yaw_quaternion(float(yaw)))


def pose_stamped(t_s: float, x: float, y: float, yaw: float = 0.0, frame_id: str = "odom") -> "PoseStamped":
    return PoseStamped(header=header(t_s, frame_id), pose=pose(x, y, yaw))


def pose_xyyaw(p) -> tuple[float, float, float]:
    """(x, y, yaw) of a Pose or PoseStamped."""
    p = getattr(p, "pose", p)
    return p.position.x, p.position.y, quaternion_yaw(p.orientation)


# --- odometry and velocity --------------------------------------------------------------------

def odometry(t_s: float, x: float, y: float, yaw: float, v: float, w: float) -> "Odometry":
    return Odometry(
        header=header(t_s, "odom"),
        child_frame_id="base_link",
        pose=PoseWithCovariance(pose=pose(x, y, yaw), covariance=_ZERO36.copy()),
        twist=TwistWithCovariance(
            twist=Twist(linear=Vector3(x=float(v), y=0.0, z=0.0), angular=Vector3(x=0.0, y=0.0, z=float(w))),
            covariance=_ZERO36.copy(),
        ),
    )


def odom_state(msg: "Odometry") -> tuple[float, float, float, float, float]:
    """(x, y, yaw, v, w) of an Odometry."""
    x, y, yaw = pose_xyyaw(msg.pose.pose)
    return x, y, yaw, msg.twist.twist.linear.x, msg.twist.twist.angular.z


def twist_stamped(t_s: float, v: float, w: float, frame_id: str = "base_link") -> "TwistStamped":
    return TwistStamped(header=header(t_s, frame_id), twist=twist(v, w))


def twist(v: float, w: float) -> "Twist":
    """A plain geometry_msgs/Twist (cmd_vel with --cmd-vel-type twist): no header, no stamp."""
    return Twist(linear=Vector3(x=float(v), y=0.0, z=0.0), angular=Vector3(x=0.0, y=0.0, z=float(w)))


def stamped_twist(tw: "Twist", stamp_ns: int, frame_id: str = "base_link") -> "TwistStamped":
    """A Twist with a header stamped `stamp_ns` (a plain Twist cmd_vel given the sim time it came at)."""
    stamp = Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
    return TwistStamped(header=Header(stamp=stamp, frame_id=frame_id), twist=tw)


def twist_of(msg) -> "Twist":
    """The Twist of a cmd_vel of either type (a TwistStamped's, or the Twist itself)."""
    return getattr(msg, "twist", msg)


# --- transforms (tf, tf_static) ---------------------------------------------------------------

def transform_stamped(t_s: float, parent: str, child: str, x: float, y: float, yaw: float) -> "TransformStamped":
    """parent -> child in the plane: the child's origin at (x, y) in parent, turned by yaw."""
    return TransformStamped(
        header=header(t_s, parent), child_frame_id=child,
        transform=Transform(translation=Vector3(x=float(x), y=float(y), z=0.0), rotation=yaw_quaternion(float(yaw))),
    )


def tf_message(transforms: list) -> "TFMessage":
    return TFMessage(transforms=list(transforms))


def transform_xyyaw(tf) -> tuple[float, float, float]:
    """(x, y, yaw) of a TransformStamped (or Transform)."""
    tr = getattr(tf, "transform", tf)
    return tr.translation.x, tr.translation.y, quaternion_yaw(tr.rotation)


# --- scans ------------------------------------------------------------------------------------

def laser_scan(t_s: float, ranges: np.ndarray, angle_min: float, angle_increment: float,
               range_min: float, range_max: float, scan_time: float, frame_id: str = "base_link") -> "LaserScan":
    ranges = np.asarray(ranges, dtype=np.float32)
    return LaserScan(
        header=header(t_s, frame_id),
        angle_min=float(angle_min),
        angle_max=float(angle_min + angle_increment * (len(ranges) - 1)),
        angle_increment=float(angle_increment),
        time_increment=0.0,
        scan_time=float(scan_time),
        range_min=float(range_min),
        range_max=float(range_max),
        ranges=ranges,
        intensities=np.zeros(0, dtype=np.float32),
    )


def scan_angles(msg: "LaserScan") -> np.ndarray:
    return msg.angle_min + msg.angle_increment * np.arange(len(msg.ranges), dtype=np.float64)


# --- paths ------------------------------------------------------------------------------------

def path(t_s: float, xy: Iterable[Sequence[float]], frame_id: str = "odom") -> "Path":
    pts = np.asarray(list(xy), dtype=float).reshape(-1, 2)
    poses = []
    for i, (x, y) in enumerate(pts):
        # Each pose faces the next node, so a ROS viewer draws the path with sensible arrows.
        j = min(i + 1, len(pts) - 1)
        k = j - 1 if j == i else i
        yaw = math.atan2(pts[j][1] - pts[k][1], pts[j][0] - pts[k][0]) if len(pts) > 1 else 0.0
        poses.append(pose_stamped(t_s, x, y, yaw, frame_id))
    return Path(header=header(t_s, frame_id), poses=poses)


def path_xy(msg: "Path") -> np.ndarray:
    """(n, 2) array of a Path's positions."""
    return np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses], dtype=float).reshape(-1, 2)


# --- maps -------------------------------------------------------------------------------------

def occupancy_grid(t_s: float, data: np.ndarray, resolution_m: float, origin_xy: tuple[float, float],
                   frame_id: str = "odom") -> "OccupancyGrid":
    data = np.asarray(data, dtype=np.int8)
    h, w = data.shape
    return OccupancyGrid(
        header=header(t_s, frame_id),
        info=MapMetaData(map_load_time=to_time(t_s), resolution=float(resolution_m), width=int(w), height=int(h),
                         origin=pose(origin_xy[0], origin_xy[1], 0.0)),
        data=np.ascontiguousarray(data).reshape(-1),
    )


def grid_arrays(msg: "OccupancyGrid") -> tuple[np.ndarray, float, tuple[float, float]]:
    """(data (h, w) int8, resolution, origin xy) of an OccupancyGrid."""
    info = msg.info
    data = np.asarray(msg.data, dtype=np.int8)
    if data.size != info.width * info.height:
        raise ValueError(f"map data has {data.size} cells, info says {info.width}x{info.height}")
    return data.reshape(info.height, info.width), float(info.resolution), (info.origin.position.x, info.origin.position.y)


# --- markers ----------------------------------------------------------------------------------

def marker(t_s: float, marker_id: int, kind: str, x: float, y: float, yaw: float, sx: float, sy: float,
           height: float = 0.5, ns: str = "obstacles", rgba=(0.1, 0.1, 0.1, 1.0), frame_id: str = "odom") -> "Marker":
    """A CYLINDER (kind 'circle', sx = sy = diameter) or CUBE (kind 'box', sx, sy = size)."""
    mtype = Marker.CYLINDER if kind == "circle" else Marker.CUBE
    return Marker(
        header=header(t_s, frame_id), ns=ns, id=int(marker_id), type=mtype, action=Marker.ADD,
        pose=pose(x, y, yaw), scale=Vector3(x=float(sx), y=float(sy), z=float(height)),
        color=ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]),
        lifetime=Duration(sec=0, nanosec=0), frame_locked=False, points=[], colors=[],
        texture_resource="", texture=CompressedImage(header=header(t_s, frame_id), format="", data=np.zeros(0, np.uint8)),
        uv_coordinates=[], text="", mesh_resource="",
        mesh_file=MeshFile(filename="", data=np.zeros(0, np.uint8)), mesh_use_embedded_materials=False,
    )


def marker_array(markers: list) -> "MarkerArray":
    return MarkerArray(markers=list(markers))


def log(t_s: float, name: str, text: str, level: int = 20) -> "Log":
    """rcl_interfaces/Log (levels: 10 debug, 20 info, 30 warn, 40 error, 50 fatal)."""
    return Log(stamp=to_time(t_s), level=level, name=name, msg=text, file="", function="", line=0)
