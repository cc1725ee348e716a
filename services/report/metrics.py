"""A run's metrics from its MCAP alone: `run_metrics(log)`; the `run --json` keys: `summary(log)`.

Definitions (sim time comes from header stamps, wall time from log_time). Only messages the bus
would have handed a service count (`Log.decoded`: wolfnav.schemas.validate's checks); per key,
`topics` gives how many were `rejected`.
- reached: the first sim/status with goal_reached whose ground truth agrees: the odom with its stamp
  (else the first one after it, else the last one) within the goal tolerance of goal_pose, whatever
  the status says; without sim/status, the first odom within the tolerance. Tolerance from the
  log's `goal_tolerance_m` metadata, else 0.25 m. No goal_pose or no odom: not reached.
- time_s: sim seconds from the first movement (the first odom more than 1 mm from the first one,
  or with |v| > 1 mm/s) to the first instant the goal counts as reached. Not reached: from the first
  movement to the last odom (the time driven), with reached = false. Measured from movement, not from
  the first plan, so that planning time (wall time at --rate 1) does not count as driving.
  `t_first_plan_s` and `t_first_move_s` are given apart.
- path_length_m: the sum of odom position steps up to the goal (to the end when not reached).
- min_clearance_m: over every odom, the least distance from the robot's center to a ground-truth
  obstacle of the latest sim/obstacles (CYLINDER: distance to the center minus scale.x / 2; CUBE:
  the exact distance to the rotated box, negative inside), minus the robot radius when known (the
  log's `robot_radius_m` metadata, or robot_radius_m=); walls are not obstacles here.
  `clearance_is_edge` says whether the radius was taken off. `min_sim_clearance_m` is sim/status's
  own clearance_m (edge to nearest obstacle or wall).
- min_scan_range_m: the least finite lidar range.
- collisions: the last sim/status collisions count (it only grows).
- control_steps: the scans answered before the goal was reached (all, when not reached), i.e. cmd_vel
  of distinct stamps: a lockstep sim republishes scan(0) until the first plan, a wall-clock-dependent
  number of times, and each copy may be answered again; the first arrival of each stamp counts. The
  answer to the scan at the goal instant is not a step to the goal (and may miss the recording).
- mean_abs_dw_rps: mean |ω_k - ω_(k-1)| over consecutive control steps; heading_change_rad: the sum of
  |Δθ| over consecutive odoms (unwrapped).
- control latency: for each scan, log_time of the cmd_vel carrying its stamp minus its log_time
  (median, p99, ms; unanswered scans counted apart).
- topics: count and rate (Hz over log_time) per key.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from wolfnav.schemas import messages as m
from wolfnav.logs.reader import Log
from wolfnav.world.geometry import box_sdf, circle_sdf, polyline_length

MOVE_EPS_M = 1e-3
DEFAULT_GOAL_TOLERANCE_M = 0.25
GOAL_EPS_M = 1e-9  # the sim compared the same floats; this only absorbs rounding
CYLINDER, CUBE = 3, 1  # visualization_msgs/Marker types


def marker_distance(px: np.ndarray, py: np.ndarray, mk) -> np.ndarray | None:
    """Signed distance from the points to a sim/obstacles marker's shape (None for other types)."""
    x, y, yaw = m.pose_xyyaw(mk.pose)
    if mk.type == CYLINDER:
        return circle_sdf(np.stack([px, py], axis=-1), (x, y), 0.5 * mk.scale.x)
    if mk.type == CUBE:
        return box_sdf(np.stack([px, py], axis=-1), (x, y), (mk.scale.x, mk.scale.y), yaw)
    return None


def _stamp(msg) -> float:
    return m.to_sec(msg.header.stamp)


def _meta_float(log: Log, name: str) -> float | None:
    try:
        return float(log.meta[name])
    except (KeyError, ValueError):
        return None


def _odom_arrays(log: Log):
    odoms = [msg for _, msg in log.decoded("odom")]
    odoms.sort(key=_stamp)
    if not odoms:
        return np.zeros(0), np.zeros((0, 5))
    t = np.array([_stamp(o) for o in odoms])
    s = np.array([m.odom_state(o) for o in odoms], dtype=float)
    return t, s


def _clearance(log: Log, t: np.ndarray, xy: np.ndarray) -> float | None:
    arrays = [msg for _, msg in log.decoded("sim/obstacles")]
    arrays.sort(key=lambda a: _stamp(a.markers[0]) if a.markers else -1.0)
    if not arrays or len(t) == 0:
        return None
    starts = np.array([_stamp(a.markers[0]) if a.markers else -math.inf for a in arrays])
    # each odom against the latest obstacle array at or before it (the first one for earlier odoms)
    which = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(arrays) - 1)
    best = math.inf
    for k in np.unique(which):
        sel = which == k
        px, py = xy[sel, 0], xy[sel, 1]
        for mk in arrays[k].markers:
            d = marker_distance(px, py, mk)
            if d is not None and d.size:
                best = min(best, float(d.min()))
    return best if math.isfinite(best) else None


def _reached_at(statuses: list, goal, tol: float, t: np.ndarray, xy: np.ndarray) -> float | None:
    """The sim time the goal counts as reached (see the module docstring), or None."""
    if goal is None or len(t) == 0:
        return None
    within = np.hypot(xy[:, 0] - goal[0], xy[:, 1] - goal[1]) <= tol + GOAL_EPS_M
    if not statuses:
        near = np.flatnonzero(within)
        return float(t[near[0]]) if near.size else None
    for s in statuses:
        if s.goal_reached:
            ts = _stamp(s)
            i = min(int(np.searchsorted(t, ts, side="left")), len(t) - 1)  # at ts, else after, else last
            if within[i]:
                return ts
    return None


def _control_steps(log: Log, t_reached: float | None) -> list:
    """One cmd_vel per stamp (the first that arrived), in stamp order; before t_reached if given."""
    first: dict[int, Any] = {}
    for _, cmd in log.decoded("cmd_vel"):
        if t_reached is None or _stamp(cmd) < t_reached:
            first.setdefault(m.to_ns(cmd.header.stamp), cmd)
    return [first[k] for k in sorted(first)]


def _percentile(a: list[float], q: float) -> float | None:
    return float(np.percentile(np.asarray(a), q)) if a else None


def run_metrics(log: Log, robot_radius_m: float | None = None, goal_tolerance_m: float | None = None) -> dict[str, Any]:
    """Every metric of the module docstring, as one JSON-ready dict (floats, ints, bools, None)."""
    radius = robot_radius_m if robot_radius_m is not None else _meta_float(log, "robot_radius_m")
    tol = goal_tolerance_m if goal_tolerance_m is not None else _meta_float(log, "goal_tolerance_m")
    tol = DEFAULT_GOAL_TOLERANCE_M if tol is None else tol
    t, st = _odom_arrays(log)
    xy = st[:, :2] if len(t) else np.zeros((0, 2))

    goals = [msg for _, msg in log.decoded("goal_pose")]
    goal = m.pose_xyyaw(goals[-1])[:2] if goals else None
    statuses = sorted((msg for _, msg in log.decoded("sim/status")), key=_stamp)
    plans = [msg for _, msg in log.decoded("plan")]

    t_reached = _reached_at(statuses, goal, tol, t, xy)
    reached = t_reached is not None

    t_move = None
    if len(t):
        moved = np.flatnonzero((np.hypot(*(xy - xy[0]).T) > MOVE_EPS_M) | (np.abs(st[:, 3]) > MOVE_EPS_M))
        t_move = float(t[moved[0]]) if moved.size else None
    end = t_reached if reached else (float(t[-1]) if len(t) else None)
    time_s = (end - t_move) if (t_move is not None and end is not None) else (0.0 if reached else None)

    upto = t <= end if end is not None else np.ones(len(t), bool)
    pts = xy[upto]
    path_length = polyline_length(pts) if len(pts) > 1 else 0.0

    clearance = _clearance(log, t, xy)
    if clearance is not None and radius is not None:
        clearance -= radius

    ranges = [np.asarray(msg.ranges, float) for _, msg in log.decoded("scan")]
    finite = [r[np.isfinite(r)] for r in ranges]
    finite = [r for r in finite if r.size]
    min_range = float(min(r.min() for r in finite)) if finite else None

    cmds = _control_steps(log, t_reached)
    w_cmd = np.array([c.twist.angular.z for c in cmds], dtype=float)
    mean_dw = float(np.abs(np.diff(w_cmd)).mean()) if len(w_cmd) > 1 else None
    heading_change = float(np.abs(np.diff(np.unwrap(st[:, 2]))).sum()) if len(t) > 1 else 0.0

    latency = _latency(log)
    return {
        "reached": reached,
        "collisions": int(statuses[-1].collisions) if statuses else 0,
        "time_s": time_s,
        "path_length_m": path_length,
        "min_clearance_m": clearance,
        "clearance_is_edge": radius is not None,
        "min_sim_clearance_m": min(float(s.clearance_m) for s in statuses) if statuses else None,
        "min_scan_range_m": min_range,
        "t_first_move_s": t_move,
        "t_first_plan_s": min(_stamp(p) for p in plans) if plans else None,
        "t_reached_s": t_reached,
        "goal": list(goal) if goal is not None else None,
        "goal_tolerance_m": tol,
        "robot_radius_m": radius,
        "final_pose": [float(v) for v in st[-1, :3]] if len(t) else None,
        "mean_abs_dw_rps": mean_dw,
        "heading_change_rad": heading_change,
        "control_steps": len(cmds),
        **latency,
        "topics": topic_stats(log),
        "log": log.path,
        "recovered": log.recovered,
    }


def scan_latencies_ms(log: Log) -> tuple[list[float], int]:
    """Per answered scan, the log_time of the first cmd_vel carrying its stamp minus the scan's own
    (one recorder, one clock), in ms; and how many scans no cmd_vel answered."""
    scans = {}
    for msg_, scan in log.decoded("scan"):
        scans.setdefault(m.to_ns(scan.header.stamp), msg_.log_time_ns)
    answers = {}
    for msg_, cmd in log.decoded("cmd_vel"):
        answers.setdefault(m.to_ns(cmd.header.stamp), msg_.log_time_ns)
    lat = [(answers[s] - t0) * 1e-6 for s, t0 in scans.items() if s in answers]
    return lat, sum(1 for s in scans if s not in answers)


def _latency(log: Log) -> dict[str, Any]:
    lat, unanswered = scan_latencies_ms(log)
    return {"control_latency_ms_median": _percentile(lat, 50), "control_latency_ms_p99": _percentile(lat, 99),
            "scans_unanswered": unanswered}


def topic_stats(log: Log) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    by: dict[str, list[int]] = {}
    types: dict[str, str] = {}
    rejected = log.rejected()
    for msg_ in log.messages:
        by.setdefault(msg_.key, []).append(msg_.log_time_ns)
        types.setdefault(msg_.key, msg_.type)
    for key in sorted(by):
        times = by[key]
        span = (max(times) - min(times)) * 1e-9
        out[key] = {"count": len(times), "rate_hz": (len(times) - 1) / span if span > 0 else None,
                    "type": types[key] or "(raw)", "rejected": rejected[key]}
    return out


SUMMARY_KEYS = ("reached", "collisions", "time_s", "path_length_m", "min_clearance_m", "log")


def summary(log: Log, **kw) -> dict[str, Any]:
    """The `wolfnav run --json` keys (docs/interfaces.md §2), from the same definitions."""
    full = run_metrics(log, **kw)
    return {k: full[k] for k in SUMMARY_KEYS}
