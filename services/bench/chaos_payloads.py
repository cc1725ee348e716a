"""Bad payloads for `wolfnav bench chaos`: garbage, and well-formed messages that say absurd things.

    kind, payload = garbage(rng, "plan", t_s=3.0)     # one flood payload for a bus key
    far_goal(rng, t_s), mismatched_map(rng, t_s), fake_success(t_s)   # single faults, CDR bytes

Garbage kinds: random bytes (with and without the CDR header), a valid message of the key's type
cut short, a valid message of another key's type, a huge declared sequence length, NaN/inf in a
field that must be finite, and absurd sizes the codec cannot see (an OccupancyGrid whose
width × height does not match its data, a Path or a goal 1e9 m away, a scan of 200 000 beams).
Everything well-formed goes through the project's codec, so it is what a real publisher could send.
"""
from __future__ import annotations

import math

import numpy as np

from wolfnav import topics
from wolfnav.schemas import codec
from wolfnav.schemas import messages as m

CDR_HEADER = b"\x00\x01\x00\x00"
FAR_M = 1e9  # a point a billion metres away: finite, so only a semantic check can refuse it


def sample(key: str, t_s: float, rng: np.random.Generator):
    """A plausible message for `key`, the base that truncation and bad values start from."""
    x, y = rng.uniform(0.0, 10.0, 2)
    if key == "clock":
        return m.clock(t_s)
    if key == "odom":
        return m.odometry(t_s, x, y, 0.3, 0.2, 0.0)
    if key == "scan":
        return m.laser_scan(t_s, rng.uniform(0.1, 5.0, 90), -math.pi, 2 * math.pi / 90, 0.05, 8.0, 0.1)
    if key == "cmd_vel":
        return m.twist_stamped(t_s, 0.3, 0.1)
    if key == "map":
        return m.occupancy_grid(t_s, np.zeros((20, 20), np.int8), 0.5, (-1.0, -1.0))
    if key == "goal_pose":
        return m.pose_stamped(t_s, x, y)
    if key in ("plan", "local_plan"):
        return m.path(t_s, [[0.0, 0.0], [x, y], [10.0, 10.0]])
    if key == "sim/obstacles":
        return m.marker_array([m.marker(t_s, 0, "circle", x, y, 0.0, 1.0, 1.0)])
    if key == "rosout":
        return m.log(t_s, "chaos", "chaos bench")
    if key in ("tf", "tf_static"):
        return m.tf_message([m.transform_stamped(t_s, "odom", "base_link", x, y, 0.3)])
    return _custom(key, t_s)


def _custom(key: str, t_s: float):
    """Our own status types, built field by field from the codec's class."""
    cls = codec.msg_class(topics.type_of(key))
    h = m.header(t_s)
    if key == "sim/status":
        return cls(header=h, collisions=0, last_contact="", goal_reached=False, distance_to_goal_m=5.0,
                   clearance_m=1.0, ignored_commands=0, lockstep_misses=0, watchdog_active=False, running=True)
    if key == "planner/status":
        return cls(header=h, planner="gsgwo", status="ok", reason="", feasible=True, plan_id=99, length_m=14.0,
                   fitness=14.0, time_ms=1.0)
    if key == "controller/status":
        return cls(header=h, controller="idwa", status="ok", reason="", v=0.2, w=0.0, local_goal_index=1,
                   replan_requested=False, candidates=10, admissible=10, xi=0.5, min_obs_m=1.0,
                   critic_names=[], critic_scores=np.zeros(0))
    raise KeyError(f"no sample message for {key!r}")


def encode(key: str, msg) -> bytes:
    return codec.encode(topics.type_of(key), msg)


def garbage(rng: np.random.Generator, key: str, t_s: float) -> tuple[str, bytes]:
    """One bad payload for `key`: (kind, bytes); the kind is drawn at random."""
    kinds = ["random", "truncated", "wrong_type", "huge_length", "nonfinite", "absurd"]
    kind = kinds[int(rng.integers(len(kinds)))]
    return kind, _MAKERS[kind](rng, key, t_s)


def _random(rng, key, t_s) -> bytes:
    body = rng.bytes(int(rng.integers(0, 2000)))
    return CDR_HEADER + body if rng.random() < 0.5 else body


def _truncated(rng, key, t_s) -> bytes:
    whole = encode(key, sample(key, t_s, rng))
    return whole[:int(rng.integers(0, max(1, len(whole) - 1)))]


def _wrong_type(rng, key, t_s) -> bytes:
    others = [k for k in topics.TOPICS if topics.type_of(k) != topics.type_of(key)]
    other = others[int(rng.integers(len(others)))]
    return encode(other, sample(other, t_s, rng))


def _huge_length(rng, key, t_s) -> bytes:
    # a valid header then a sequence/string length of 2^31 - 1 with nothing behind it
    return CDR_HEADER + b"\x00" * 8 + b"\x00\x00\x00\x00" + (0x7FFFFFFF).to_bytes(4, "little") + rng.bytes(16)


def _nonfinite(rng, key, t_s) -> bytes:
    bad = [math.nan, math.inf, -math.inf][int(rng.integers(3))]
    msg = sample(key, t_s, rng)
    if key == "odom":
        msg.pose.pose.position.x = bad
    elif key == "scan":
        msg.angle_increment = bad  # ranges may be inf (REP 117), the geometry may not
    elif key == "cmd_vel":
        msg.twist.linear.x = bad
    elif key == "map":
        msg.info.resolution = bad
    elif key == "goal_pose":
        msg.pose.position.y = bad
    elif key in ("plan", "local_plan"):
        msg.poses[1].pose.position.x = bad
    elif key == "sim/status":
        msg.distance_to_goal_m = bad
    elif key == "controller/status":
        msg.v = bad
    elif key == "planner/status":
        msg.length_m = bad
    elif key == "sim/obstacles":
        msg.markers[0].pose.position.x = bad
    else:  # clock, rosout: no float field; a NaN odometry on their key is a wrong type as well
        return encode("odom", m.odometry(t_s, bad, 0.0, 0.0, 0.0, 0.0))
    return encode(key, msg)


def _absurd(rng, key, t_s) -> bytes:
    """Finite, decodable, and impossible: only a semantic check catches these."""
    if key == "map" or rng.random() < 0.25:
        return bad_grid(rng, t_s)
    if key in ("plan", "local_plan", "goal_pose"):
        far = [[0.0, 0.0], [FAR_M, -FAR_M], [10.0, 10.0]]
        return encode(key, m.path(t_s, far) if key != "goal_pose" else m.pose_stamped(t_s, FAR_M, FAR_M))
    if key == "scan":
        return encode("scan", m.laser_scan(t_s, np.full(200_000, 3.0), -math.pi, 1e-9, 0.05, 8.0, 0.1))
    if key == "odom":
        return encode("odom", m.odometry(t_s, FAR_M, -FAR_M, 0.0, 1e6, 1e6))
    if key == "cmd_vel":
        return encode("cmd_vel", m.twist_stamped(t_s, 1e6, -1e6))
    if key in ("tf", "tf_static"):
        return encode(key, m.tf_message([m.transform_stamped(t_s, "odom", "base_link", FAR_M, 0.0, 0.0)]))
    return bad_grid(rng, t_s) if key == "rosout" else _wrong_type(rng, key, t_s)


def bad_grid(rng, t_s) -> bytes:
    """An OccupancyGrid whose width × height is not the number of cells it carries."""
    grid = m.occupancy_grid(t_s, np.zeros((10, 10), np.int8), 0.1, (-1.0, -1.0))
    grid.info.width, grid.info.height = int(rng.integers(11, 5000)), int(rng.integers(11, 5000))
    return encode("map", grid)


_MAKERS = {"random": _random, "truncated": _truncated, "wrong_type": _wrong_type, "huge_length": _huge_length,
           "nonfinite": _nonfinite, "absurd": _absurd}


# --- single well-formed faults ----------------------------------------------------------------

def far_goal(rng: np.random.Generator, t_s: float) -> tuple[str, bytes]:
    """A goal_pose far outside any map: (detail, bytes)."""
    d = float(10.0 ** rng.uniform(3, 9))
    return f"goal at ({d:.3g}, {d:.3g}) m", encode("goal_pose", m.pose_stamped(t_s, d, d))


def mismatched_map(rng: np.random.Generator, t_s: float) -> tuple[str, bytes]:
    """A consistent OccupancyGrid of another world: shifted, rescaled and strewn with blocks."""
    res = float(rng.choice([0.05, 0.2, 1.0]))
    h, w = int(rng.integers(20, 120)), int(rng.integers(20, 120))
    data = np.zeros((h, w), np.int8)
    for _ in range(int(rng.integers(3, 15))):
        r, c = int(rng.integers(h)), int(rng.integers(w))
        data[r:r + int(rng.integers(2, 12)), c:c + int(rng.integers(2, 12))] = 100
    ox, oy = rng.uniform(-50.0, 50.0, 2)
    detail = f"{w}x{h} cells of {res:g} m at origin ({ox:.1f}, {oy:.1f})"
    return detail, encode("map", m.occupancy_grid(t_s, data, res, (float(ox), float(oy))))


def fake_success(t_s: float) -> tuple[str, bytes]:
    """A sim/status that claims the goal is reached, wherever the robot is (issue 18, item 4)."""
    status = _custom("sim/status", t_s)
    status.goal_reached, status.distance_to_goal_m = True, 0.0
    return "sim/status goal_reached=true", encode("sim/status", status)
