"""Semantic checks of decoded messages: the one gate between the wire and a service's logic.

    msg = decode("nav_msgs/msg/Path", payload)   # DecodeError: does not decode, NaN/inf, or fails below
    problem("nav_msgs/msg/Path", msg)            # '' or the first reason, naming the field

The codec checks structure and finite values; this module checks what a well-formed payload can
still get wrong: sizes that disagree (an OccupancyGrid whose width x height is not its data), sizes
and positions no robot needs (a waypoint 1e9 m away, which a controller resampling its path at 5 cm
would turn into 211 GiB). The bus node (wolfnav.bus.node) and the recording reader
(wolfnav.logs.reader, for `wolfnav report`) both decode through `decode`, so a message that a
service would never see is not counted by the report either.

Bounds (documented in the README's "The bus" section):
- WORLD_LIMIT_M: every position (pose, path node, map corner, marker) within 10 km of the
  origin on both axes. A map is far smaller; a pose beyond that is an input error, whatever map
  the receiver has.
- a Path: at most MAX_PATH_POSES nodes and MAX_PATH_LENGTH_M of length.
- an OccupancyGrid: width x height == len(data), at most MAX_GRID_CELLS cells, resolution in
  [MIN_RESOLUTION_M, MAX_RESOLUTION_M], cells -1 (unknown) or 0 to 100 (ROS map convention).
- a LaserScan: at most MAX_BEAMS beams, angle_increment not 0, angle_max where angle_min and the
  increments put the last beam (within 1.5 increments: drivers round), range_max > range_min >= 0,
  intensities empty or one per beam.
- velocities (Twist, TwistStamped, Odometry's twist): |linear| <= MAX_SPEED_MPS, |angular| <=
  MAX_TURN_RPS.
- a header stamp (a TFMessage's: each transform's): nanosec below 1e9; a transform's translation
  within WORLD_LIMIT_M.
"""
from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from wolfnav.schemas import codec

WORLD_LIMIT_M = 10_000.0  # |x|, |y|, |z| of any position [m]
MAX_PATH_POSES = 100_000
MAX_PATH_LENGTH_M = 50_000.0  # a 5 cm resampling of the longest path: 10^6 points, 16 MB
MAX_GRID_CELLS = 25_000_000  # 250 m x 250 m at 5 cm; the mapserver refuses to make more (mapserver.raster)
MIN_RESOLUTION_M, MAX_RESOLUTION_M = 1e-3, 100.0
MAX_BEAMS = 100_000
MAX_SPEED_MPS = 100.0
MAX_TURN_RPS = 100.0
MAX_MARKERS = 100_000


class InvalidMessage(codec.DecodeError):
    """A payload that decodes but fails a semantic check."""


def decode(typename: str, data: bytes | memoryview) -> Any:
    """Decode strictly (codec.decode, finite values) and check; DecodeError (or InvalidMessage)."""
    msg = codec.decode(typename, data)
    try:
        why = problem(typename, msg)
    except Exception as exc:  # a check tripping over an odd value: the message is what is wrong
        why = f"{type(exc).__name__}: {exc}"
    if why:
        raise InvalidMessage(f"invalid {typename}: {why}")
    return msg


def problem(typename: str, msg: Any) -> str:
    """The first reason `msg` is not acceptable as `typename`, or ''."""
    header = getattr(msg, "header", None)
    if header is not None and not 0 <= header.stamp.nanosec < 1_000_000_000:
        return f"header.stamp.nanosec {header.stamp.nanosec} is not below 1e9"
    check = _CHECKS.get(typename)
    return check(msg) if check is not None else ""


# --- pieces -----------------------------------------------------------------------------------

def _position(p, field: str) -> str:
    """A geometry_msgs/Point within WORLD_LIMIT_M."""
    for axis in ("x", "y", "z"):
        v = getattr(p, axis)
        if abs(v) > WORLD_LIMIT_M:
            return f"{field}.{axis} = {v:g} m is beyond the {WORLD_LIMIT_M:g} m world limit"
    return ""


def _twist(tw, field: str) -> str:
    for part, limit, unit in (("linear", MAX_SPEED_MPS, "m/s"), ("angular", MAX_TURN_RPS, "rad/s")):
        vec = getattr(tw, part)
        for axis in ("x", "y", "z"):
            v = getattr(vec, axis)
            if abs(v) > limit:
                return f"{field}.{part}.{axis} = {v:g} {unit} is beyond {limit:g} {unit}"
    return ""


# --- per type ---------------------------------------------------------------------------------

def _occupancy_grid(msg) -> str:
    info = msg.info
    w, h, n = int(info.width), int(info.height), int(np.size(msg.data))
    if w * h != n:
        return f"info.width x info.height = {w} x {h} = {w * h} cells, but data has {n}"
    if n > MAX_GRID_CELLS:
        return f"{w} x {h} = {n} cells is more than {MAX_GRID_CELLS}"
    res = float(info.resolution)
    if not MIN_RESOLUTION_M <= res <= MAX_RESOLUTION_M:
        return f"info.resolution = {res:g} m is outside [{MIN_RESOLUTION_M:g}, {MAX_RESOLUTION_M:g}] m"
    o = info.origin.position
    why = _position(o, "info.origin.position")
    if why:
        return why
    for axis, size in (("x", w * res), ("y", h * res)):
        far = abs(getattr(o, axis)) + size
        if far > WORLD_LIMIT_M:
            return f"the map reaches {far:g} m on {axis}, beyond the {WORLD_LIMIT_M:g} m world limit"
    if n:
        data = np.asarray(msg.data)
        lo, hi = int(data.min()), int(data.max())
        if lo < -1 or hi > 100:
            return f"data holds {lo if lo < -1 else hi}; cells are -1 (unknown) or 0 to 100"
    return ""


def _pose_stamped(msg) -> str:
    return _position(msg.pose.position, "pose.position")


def _path(msg) -> str:
    n = len(msg.poses)
    if n > MAX_PATH_POSES:
        return f"{n} poses is more than {MAX_PATH_POSES}"
    if n == 0:
        return ""
    xyz = np.array([(p.pose.position.x, p.pose.position.y, p.pose.position.z) for p in msg.poses])
    far = np.flatnonzero(np.abs(xyz).max(axis=1) > WORLD_LIMIT_M)
    if far.size:
        return _position(msg.poses[int(far[0])].pose.position, f"poses[{int(far[0])}].pose.position")
    length = float(np.hypot(*np.diff(xyz[:, :2], axis=0).T).sum())
    if length > MAX_PATH_LENGTH_M:
        return f"the path is {length:g} m long, more than {MAX_PATH_LENGTH_M:g} m"
    return ""


def _laser_scan(msg) -> str:
    n = int(np.size(msg.ranges))
    if n > MAX_BEAMS:
        return f"{n} ranges is more than {MAX_BEAMS}"
    ni = int(np.size(msg.intensities))
    if ni not in (0, n):
        return f"{ni} intensities for {n} ranges (give none or one per range)"
    if not 0.0 <= msg.range_min < msg.range_max:
        return f"range_min {msg.range_min:g}, range_max {msg.range_max:g}: need 0 <= range_min < range_max"
    inc = float(msg.angle_increment)
    for name in ("angle_min", "angle_max"):
        if abs(getattr(msg, name)) > 4.0 * math.pi:
            return f"{name} = {getattr(msg, name):g} rad is beyond 4 pi"
    if n >= 2:
        if inc == 0.0:
            return f"angle_increment is 0 for {n} beams"
        if abs(inc) * (n - 1) > 2.0 * math.pi + abs(inc) + 1e-6:
            return f"{n} beams of {inc:g} rad span more than a turn"
        end = msg.angle_min + inc * (n - 1)
        if abs(end - msg.angle_max) > 1.5 * abs(inc) + 1e-6:
            return (f"angle_max = {msg.angle_max:g} rad, but angle_min + (n - 1) x angle_increment = {end:g} rad "
                    f"({n} beams)")
    return ""


def _twist_stamped(msg) -> str:
    return _twist(msg.twist, "twist")


def _odometry(msg) -> str:
    return _position(msg.pose.pose.position, "pose.pose.position") or _twist(msg.twist.twist, "twist.twist")


def _tf_message(msg) -> str:
    for i, tf in enumerate(msg.transforms):
        why = _position(tf.transform.translation, f"transforms[{i}].transform.translation")
        if why:
            return why
        if not 0 <= tf.header.stamp.nanosec < 1_000_000_000:
            return f"transforms[{i}].header.stamp.nanosec {tf.header.stamp.nanosec} is not below 1e9"
    return ""


def _marker_array(msg) -> str:
    if len(msg.markers) > MAX_MARKERS:
        return f"{len(msg.markers)} markers is more than {MAX_MARKERS}"
    for i, mk in enumerate(msg.markers):
        why = _position(mk.pose.position, f"markers[{i}].pose.position")
        if why:
            return why
    return ""


def _controller_status(msg) -> str:
    if len(msg.critic_names) != np.size(msg.critic_scores):
        return f"{len(msg.critic_names)} critic_names for {np.size(msg.critic_scores)} critic_scores"
    return ""


_CHECKS: dict[str, Callable[[Any], str]] = {
    "nav_msgs/msg/OccupancyGrid": _occupancy_grid,
    "geometry_msgs/msg/PoseStamped": _pose_stamped,
    "nav_msgs/msg/Path": _path,
    "sensor_msgs/msg/LaserScan": _laser_scan,
    "geometry_msgs/msg/Twist": lambda msg: _twist(msg, "twist"),
    "geometry_msgs/msg/TwistStamped": _twist_stamped,
    "nav_msgs/msg/Odometry": _odometry,
    "tf2_msgs/msg/TFMessage": _tf_message,
    "visualization_msgs/msg/MarkerArray": _marker_array,
    "wolfnav_msgs/msg/ControllerStatus": _controller_status,
}
