"""Bus messages -> Rerun, shared by `wolfnav view` (from a log) and `wolfnav viz` (live).

    rec = rr.RecordingStream("wolfnav")
    viz = RerunLogger(rec, robot_radius_m=0.2)
    viz.log_message("odom", odom_msg)          # any decoded bus message, by key

Timeline `sim_time` (seconds) from each message's header stamp; a 3D world, z up, z = 0 the floor.
The entity tree is the TF tree: `world` is odom, `world/robot` is base_link (its Transform3D from
tf, the pose Nav2 and RViz place the robot by), so a scan is logged as measured, in its own frame,
and Rerun puts it in the world. A recording without tf (older ones, a robot bag without it) moves
the robot frame by odom instead. A scan in a frame that tf_static hangs below base_link (`laser`)
goes to world/robot/<frame>/scan.

| entity | archetype | from |
|---|---|---|
| world | ViewCoordinates RIGHT_HAND_Z_UP (static) | - |
| world/map | Points3D, one square point per occupied cell (static, the latest map) | map |
| world/goal | Points3D | goal_pose |
| world/obstacles/<id> | Boxes3D (CUBE) or Cylinders3D (CYLINDER), logged when they move | sim/obstacles |
| world/robot | Transform3D odom -> base_link: the robot frame | tf (odom until a tf comes) |
| world/robot/footprint | LineStrips3D in base_link: the footprint circle and a heading tick (static) | - |
| world/robot/<frame> | Transform3D base_link -> frame (the lidar mount, static) | tf_static |
| world/robot/scan | Points3D, lidar returns in the scan's frame, placed by the transforms | scan |
| world/trail | LineStrips3D: the driven path so far | odom |
| world/plan | LineStrips3D + Points3D key nodes | plan |
| world/local_plan | LineStrips3D, the chosen rollout | local_plan |
| plots/v, plots/w | Scalars, measured (odom) | odom |
| plots/cmd_v, plots/cmd_w | Scalars, commanded | cmd_vel |
| plots/clearance | Scalars, sim/status clearance_m (ground truth) | sim/status |
| plots/min_range | Scalars, least finite lidar range | scan |
| plots/critics/<name> | Scalars, the winner's weighted score per critic | controller/status |
| log/rosout | TextLog | rosout |
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import rerun as rr

from wolfnav.schemas import messages as m

CYLINDER, CUBE = 3, 1
FOOTPRINT_SEGMENTS = 32
TRAIL_MAX = 20000  # odom points kept for world/robot/trail
ROBOT_FRAME = "base_link"
ENTITY_PATHS = ("world/map", "world/goal", "world/obstacles", "world/robot", "world/robot/footprint", "world/trail",
                "world/robot/scan",
                "world/plan", "world/local_plan", "plots/v", "plots/w", "plots/cmd_v", "plots/cmd_w",
                "plots/clearance", "plots/min_range", "plots/critics")


def stamp_s(msg) -> float | None:
    """Sim time of a message: its header stamp, Clock's clock, Log's stamp, a MarkerArray's first marker."""
    if hasattr(msg, "header"):
        return m.to_sec(msg.header.stamp)
    if hasattr(msg, "clock"):
        return m.to_sec(msg.clock)
    if hasattr(msg, "stamp"):
        return m.to_sec(msg.stamp)
    markers = getattr(msg, "markers", None)
    if markers:
        return m.to_sec(markers[0].header.stamp)
    return None


def _xyz(xy: np.ndarray, z: float = 0.0) -> np.ndarray:
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    return np.column_stack([xy, np.full(len(xy), z)])


class RerunLogger:
    """Keeps the little state the view needs (latest pose, trail, obstacles already logged)."""

    def __init__(self, rec: rr.RecordingStream, robot_radius_m: float = 0.2):
        self.rec = rec
        self.robot_radius_m = robot_radius_m
        self.pose: tuple[float, float, float] | None = None
        self.trail: list[tuple[float, float]] = []
        self._obstacles: dict[int, tuple] = {}
        self._tf_seen = False  # once a tf moved the robot frame, odom no longer does
        self._frames = {ROBOT_FRAME: "world/robot"}  # TF frame -> entity (tf_static adds the sensors')
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._log_footprint()
        self._handlers = {
            "tf": self.log_tf, "tf_static": self.log_tf_static,
            "map": self.log_map, "goal_pose": self.log_goal, "sim/obstacles": self.log_obstacles,
            "odom": self.log_odom, "scan": self.log_scan, "plan": self.log_plan, "local_plan": self.log_local_plan,
            "cmd_vel": self.log_cmd_vel, "sim/status": self.log_sim_status,
            "controller/status": self.log_controller_status, "rosout": self.log_rosout,
        }

    def log_message(self, key: str, msg: Any) -> bool:
        """Log one decoded bus message on the sim_time of its stamp; False for keys not drawn."""
        handler = self._handlers.get(key)
        if handler is None:
            return False
        t = stamp_s(msg)
        if t is not None:
            self.rec.set_time("sim_time", duration=t)
        handler(msg)
        return True

    # --- world ----------------------------------------------------------------------------------
    def log_map(self, msg) -> None:
        data, res, (ox, oy) = m.grid_arrays(msg)
        rows, cols = np.nonzero((data >= 50) | (data < 0))
        xy = np.column_stack([ox + (cols + 0.5) * res, oy + (rows + 0.5) * res])
        self.rec.log("world/map", rr.Points3D(_xyz(xy, -0.01), radii=0.5 * res, colors=[60, 60, 60]), static=True)

    def log_goal(self, msg) -> None:
        x, y, _ = m.pose_xyyaw(msg)
        self.rec.log("world/goal", rr.Points3D([[x, y, 0.0]], radii=0.12, colors=[240, 200, 0], labels=["goal"]))

    def log_obstacles(self, msg) -> None:
        for mk in msg.markers:
            x, y, yaw = m.pose_xyyaw(mk.pose)
            state = (mk.type, round(x, 6), round(y, 6), round(yaw, 6), mk.scale.x, mk.scale.y)
            if self._obstacles.get(mk.id) == state:
                continue  # not moved: nothing new to log
            self._obstacles[mk.id] = state
            path = f"world/obstacles/{mk.id}"
            h = mk.scale.z or 0.5
            if mk.type == CYLINDER:
                self.rec.log(path, rr.Cylinders3D(lengths=[h], radii=[0.5 * mk.scale.x], centers=[[x, y, 0.5 * h]],
                                                  colors=[200, 120, 40]))
            elif mk.type == CUBE:
                self.rec.log(path, rr.Boxes3D(centers=[[x, y, 0.5 * h]], half_sizes=[[0.5 * mk.scale.x, 0.5 * mk.scale.y, 0.5 * h]],
                                              rotation_axis_angles=[rr.RotationAxisAngle(axis=[0, 0, 1], radians=yaw)],
                                              colors=[200, 120, 40], fill_mode="solid"))

    def _log_footprint(self) -> None:
        """The footprint in base_link, once: the robot frame's transform moves it."""
        a = np.linspace(0.0, 2.0 * math.pi, FOOTPRINT_SEGMENTS + 1)
        r = self.robot_radius_m
        circle = np.column_stack([r * np.cos(a), r * np.sin(a), np.zeros_like(a)])
        tick = [[0.0, 0.0, 0.0], [r, 0.0, 0.0]]
        self.rec.log("world/robot/footprint", rr.LineStrips3D([circle, tick], colors=[[220, 40, 40]], radii=0.015),
                     static=True)

    def _log_robot_frame(self, x: float, y: float, yaw: float) -> None:
        self.pose = (x, y, yaw)
        self.rec.log("world/robot", _transform(x, y, yaw))

    def log_tf(self, msg) -> None:
        """odom -> base_link moves the robot frame; other transforms are not drawn."""
        for tf in msg.transforms:
            if tf.header.frame_id == "odom" and tf.child_frame_id == ROBOT_FRAME:
                self._tf_seen = True
                self.rec.set_time("sim_time", duration=m.to_sec(tf.header.stamp))
                self._log_robot_frame(*m.transform_xyyaw(tf))

    def log_tf_static(self, msg) -> None:
        """base_link -> a sensor frame: a fixed child entity of the robot."""
        for tf in msg.transforms:
            if tf.header.frame_id == ROBOT_FRAME and tf.child_frame_id not in self._frames:
                path = f"world/robot/{_entity_name(tf.child_frame_id)}"
                self._frames[tf.child_frame_id] = path
                self.rec.log(path, _transform(*m.transform_xyyaw(tf)), static=True)

    def log_odom(self, msg) -> None:
        x, y, th, v, w = m.odom_state(msg)
        if not self._tf_seen:
            self._log_robot_frame(x, y, th)
        self.trail.append((x, y))
        if len(self.trail) > TRAIL_MAX:
            self.trail = self.trail[-TRAIL_MAX:]
        if len(self.trail) % 5 == 1:  # every 5th odom: the trail grows without a quadratic cost
            self.rec.log("world/trail", rr.LineStrips3D([_xyz(self.trail)], colors=[[220, 40, 40]], radii=0.01))
        self.rec.log("plots/v", rr.Scalars(v))
        self.rec.log("plots/w", rr.Scalars(w))

    def log_scan(self, msg) -> None:
        """The returns in the scan's own frame (base_link, or a frame tf_static placed)."""
        ranges = np.asarray(msg.ranges, dtype=float)
        ok = np.isfinite(ranges)
        if ok.any():
            self.rec.log("plots/min_range", rr.Scalars(float(ranges[ok].min())))
        ang = m.scan_angles(msg)[ok]
        pts = np.column_stack([ranges[ok] * np.cos(ang), ranges[ok] * np.sin(ang)])
        frame = self._frames.get(msg.header.frame_id, "world/robot")
        self.rec.log(f"{frame}/scan", rr.Points3D(_xyz(pts, 0.05), radii=0.03, colors=[0, 160, 255]))

    def log_plan(self, msg) -> None:
        xy = m.path_xy(msg)
        self.rec.log("world/plan", rr.LineStrips3D([_xyz(xy, 0.02)], colors=[[30, 90, 220]], radii=0.025),
                     rr.Points3D(_xyz(xy, 0.02), radii=0.06, colors=[30, 90, 220]))

    def log_local_plan(self, msg) -> None:
        xy = m.path_xy(msg)
        self.rec.log("world/local_plan", rr.LineStrips3D([_xyz(xy, 0.03)], colors=[[40, 200, 80]], radii=0.02))

    # --- plots ----------------------------------------------------------------------------------
    def log_cmd_vel(self, msg) -> None:
        """Either cmd_vel type (a plain Twist is drawn at the latest sim time)."""
        tw = m.twist_of(msg)
        self.rec.log("plots/cmd_v", rr.Scalars(tw.linear.x))
        self.rec.log("plots/cmd_w", rr.Scalars(tw.angular.z))

    def log_sim_status(self, msg) -> None:
        self.rec.log("plots/clearance", rr.Scalars(msg.clearance_m))

    def log_controller_status(self, msg) -> None:
        for name, score in zip(msg.critic_names, np.asarray(msg.critic_scores, dtype=float)):
            self.rec.log(f"plots/critics/{name}", rr.Scalars(float(score)))

    def log_rosout(self, msg) -> None:
        level = {10: "DEBUG", 20: "INFO", 30: "WARN", 40: "ERROR", 50: "CRITICAL"}.get(int(msg.level), "INFO")
        self.rec.log("log/rosout", rr.TextLog(f"{msg.name}: {msg.msg}", level=level))


def _transform(x: float, y: float, yaw: float) -> rr.Transform3D:
    """A planar TF transform (child origin at x, y, turned by yaw about z) as Rerun's."""
    return rr.Transform3D(translation=[x, y, 0.0], rotation=rr.RotationAxisAngle(axis=[0.0, 0.0, 1.0], radians=yaw))


def _entity_name(frame_id: str) -> str:
    """A TF frame name as one entity path part (TF allows '/'; Rerun would nest on it)."""
    return frame_id.strip("/").replace("/", "_") or "frame"


def has_display() -> bool:
    import os
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
