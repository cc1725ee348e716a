"""What happened in one run, judged from the simulator's ground truth in its recording.

    verdict = judge(read_log("run.mcap"), scenario, shortest_m=8.5, timeout_s=100.0)

Only what the sim published counts, never the controller's view of the world:
- the robot's pose and speed: `odom` (the sim's ground truth, CONTRACT §3);
- obstacles where they really were: `sim/obstacles` markers (id = index in the scenario file);
- contact: the sim's own contact report, the first `sim/status` with collisions > 0 (`last_contact`
  names the obstacle index or "wall") and its `rosout` line "collision with ... at t = T s", which
  gives T exactly (the status comes at the next scan). A near miss is not a contact, however close.
- at contact: the robot's speed, and whether it was moving toward what it hit ("at fault"): the
  component of its own velocity along the direction to the nearest point of that obstacle (or wall)
  above AT_FAULT_MPS. A mover that runs into a robot standing or driving away is not the robot's fault.
- success = reached (sim/status goal_reached) without any contact; timeout = neither, with the sim
  clock at the timeout; anything else ends "stopped" with the launcher's reason (no feasible plan...).

Scores over the shortest path length L* (the world's [meta] shortest_path_m, else computed):
- ratio = path length / L*; SPL = success · L* / max(path length, L*) (Anderson et al. 2018);
- BARN's score = success · t_opt / clip(t, 2 t_opt, 8 t_opt), t_opt = L* / 2 m/s.
The path length stops where the goal counts as reached, up to goal_tolerance before the goal that
L* runs to, so a ratio a little under 1 is possible.
Planner and controller records: plan_feasible (some planner/status answer was feasible),
replans (published plans after the first: distinct plan_id), recoveries (controller/status entering
"recovering").
"""
from __future__ import annotations

import math
import re

import numpy as np

from wolfnav.report.metrics import marker_distance, run_metrics
from wolfnav.schemas import messages as m

AT_FAULT_MPS = 0.05  # robot speed toward the obstacle above which a contact is the robot's doing
BARN_SPEED_MPS = 2.0  # BARN's t_opt = shortest length / 2 m/s
_CONTACT_LINE = re.compile(r"collision with (the wall|obstacle (\d+)) at t = ([0-9.]+) s")


def _stamp(msg) -> float:
    return m.to_sec(msg.header.stamp)


def contacts(log) -> list[tuple[float, int | str]]:
    """(t, what) of every contact the sim reported, in time order; what = obstacle index (int) or
    "wall". From its rosout lines; without them, each sim/status whose collisions count grew."""
    found = []
    for _, msg in sorted(log.decoded("rosout"), key=lambda e: e[0].log_time_ns):
        if msg.name.startswith("sim"):
            hit = _CONTACT_LINE.search(msg.msg)
            if hit:
                found.append((float(hit.group(3)), "wall" if hit.group(2) is None else int(hit.group(2))))
    if found:
        return found
    seen = 0
    for s in sorted((msg for _, msg in log.decoded("sim/status")), key=_stamp):
        if s.collisions > seen:
            seen = s.collisions
            what = s.last_contact
            found.append((_stamp(s), int(what) if what.isdigit() else what or "unknown"))
    return found


def _contact(log):
    """(t, what) of the first contact the sim reported; None if none."""
    found = contacts(log)
    return found[0] if found else None


def _markers_at(log, t: float):
    """{id: marker} of the last sim/obstacles at or before t (the first one before it exists), and
    the one before that with its stamp difference, for the obstacle's own velocity."""
    arrays = sorted((a for _, a in log.decoded("sim/obstacles") if a.markers), key=lambda a: _stamp(a.markers[0]))
    if not arrays:
        return {}, {}, 0.0
    stamps = [_stamp(a.markers[0]) for a in arrays]
    k = max(0, int(np.searchsorted(stamps, t, side="right")) - 1)
    now = {mk.id: mk for mk in arrays[k].markers}
    prev = {mk.id: mk for mk in arrays[k - 1].markers} if k > 0 else {}
    return now, prev, (stamps[k] - stamps[k - 1]) if k > 0 else 0.0


def _direction_to(p: np.ndarray, what, markers, bounds) -> tuple[np.ndarray | None, float | None]:
    """Unit vector from p toward the nearest point of the obstacle (or the nearest wall), and the edge distance."""
    if what == "wall":
        xmin, ymin, xmax, ymax = bounds
        gaps = {(-1, 0): p[0] - xmin, (1, 0): xmax - p[0], (0, -1): p[1] - ymin, (0, 1): ymax - p[1]}
        d, gap = min(gaps.items(), key=lambda kv: kv[1])
        return np.array(d, float), float(gap)
    mk = markers.get(what)
    if mk is None:
        return None, None
    e = 1e-4  # the distance field's gradient points away from the obstacle
    f = lambda x, y: float(marker_distance(np.array([x]), np.array([y]), mk)[0])  # noqa: E731
    g = np.array([f(p[0] + e, p[1]) - f(p[0] - e, p[1]), f(p[0], p[1] + e) - f(p[0], p[1] - e)])
    n = np.hypot(*g)
    return (-g / n if n > 0 else None), f(p[0], p[1])


def contact_details(log, scenario, t: float, what) -> dict:
    """Speed at contact and fault, from the odom at or just before t and the obstacles then."""
    odoms = sorted((o for _, o in log.decoded("odom")), key=_stamp)
    before = [o for o in odoms if _stamp(o) <= t + 1e-9] or odoms[:1]
    out = {"contact_t_s": t, "contact_with": what, "contact_speed_mps": None, "at_fault": None,
           "toward_mps": None, "obstacle_speed_mps": None}
    if not before:
        return out
    x, y, yaw, v, _w = m.odom_state(before[-1])
    p = np.array([x, y])
    vel = v * np.array([math.cos(yaw), math.sin(yaw)])
    now, prev, dt = _markers_at(log, t)
    n, _gap = _direction_to(p, what, now, scenario.bounds)
    out["contact_speed_mps"] = abs(float(v))
    if n is not None:
        toward = float(vel @ n)
        out["toward_mps"] = toward
        out["at_fault"] = toward > AT_FAULT_MPS
    if isinstance(what, int) and what in now and what in prev and dt > 0:
        a, b = m.pose_xyyaw(prev[what].pose), m.pose_xyyaw(now[what].pose)
        out["obstacle_speed_mps"] = math.hypot(b[0] - a[0], b[1] - a[1]) / dt
    return out


def _planner_records(log) -> dict:
    statuses = sorted((s for _, s in log.decoded("planner/status")), key=_stamp)
    plan_ids = {s.plan_id for s in statuses if s.feasible}
    plans = len(list(log.decoded("plan")))
    states = [c.status for c in sorted((c for _, c in log.decoded("controller/status")), key=_stamp)]
    recoveries = sum(1 for a, b in zip([""] + states, states) if b == "recovering" and a != "recovering")
    return {
        "plan_feasible": any(s.feasible for s in statuses),
        "planner_status": statuses[-1].status if statuses else None,
        "replans": max(len(plan_ids), plans) - 1 if (plan_ids or plans) else 0,
        "recoveries": recoveries,
    }


def scores(success: bool, path_m: float | None, time_s: float | None, shortest_m: float | None) -> dict:
    """ratio to the shortest path, SPL and BARN's score (module docstring)."""
    if not shortest_m or not math.isfinite(shortest_m):
        return {"path_ratio": None, "spl": None, "barn_score": None}
    ratio = path_m / shortest_m if path_m else None
    spl = shortest_m / max(path_m, shortest_m) if success and path_m else 0.0
    t_opt = shortest_m / BARN_SPEED_MPS
    barn = t_opt / float(np.clip(time_s, 2 * t_opt, 8 * t_opt)) if success and time_s is not None else 0.0
    return {"path_ratio": ratio, "spl": spl, "barn_score": barn}


def judge(log, scenario, shortest_m: float | None, timeout_s: float, reason: str = "") -> dict:
    """One run's verdict: outcome, contact details, times, lengths, scores, planner records."""
    metrics = run_metrics(log, robot_radius_m=scenario.robot.radius_m)
    contact = _contact(log)
    reached = bool(metrics["reached"])
    statuses = [s for _, s in log.decoded("sim/status")]
    t_end = max((_stamp(s) for s in statuses), default=0.0)
    success = reached and contact is None
    if contact is not None:
        outcome = "contact"
    elif reached:
        outcome = "success"
    elif reason == "timeout" or t_end >= timeout_s - 0.5:
        outcome = "timeout"
    else:
        outcome = "stopped"
    verdict = {
        "outcome": outcome,
        "success": success,
        "reached": reached,
        "contact": contact is not None,
        "timeout": outcome == "timeout",
        "reason": reason,
        "sim_time_s": metrics["time_s"],
        "sim_end_s": t_end,
        "path_length_m": metrics["path_length_m"],
        "min_clearance_m": metrics["min_clearance_m"],
        "shortest_m": shortest_m,
        "distance_to_goal_m": float(statuses[-1].distance_to_goal_m) if statuses else None,
        **scores(success, metrics["path_length_m"], metrics["time_s"], shortest_m),
        **_planner_records(log),
    }
    if contact is not None:
        verdict.update(contact_details(log, scenario, *contact))
    return verdict


def describe(v: dict) -> str:
    """One line saying what happened (for the failures list)."""
    if v["outcome"] == "contact":
        what = "the wall" if v["contact_with"] == "wall" else f"obstacle {v['contact_with']}"
        fault = {True: "at fault", False: "not at fault", None: "fault unknown"}[v["at_fault"]]
        toward = "" if v.get("toward_mps") is None else f" ({v['toward_mps']:.2f} m/s toward it)"
        mover = "" if not v.get("obstacle_speed_mps") else f"; the obstacle moved at {v['obstacle_speed_mps']:.2f} m/s"
        return (f"contact with {what} at t = {v['contact_t_s']:.2f} s, robot at {v['contact_speed_mps'] or 0:.2f} m/s, "
                f"{fault}{toward}{mover}")
    if v["outcome"] == "timeout":
        return (f"timeout at {v['sim_end_s']:.1f} s, {v['distance_to_goal_m'] or 0:.2f} m from the goal after "
                f"{v['path_length_m']:.1f} m, {v['replans']} replans, {v['recoveries']} recoveries")
    return f"stopped: {v['reason'] or 'no reason given'}"
