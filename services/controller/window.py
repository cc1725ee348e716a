"""The dynamic window and the rollouts of DWA (Sec. 4, formulas 21 to 24), all candidates at once.

Rollouts are made in the robot frame (start at the origin, heading 0), where the lidar points
already are, so the distance field needs no transform; `to_world` moves them onto the pose.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from wolfnav.world.robot import RobotLimits


@dataclass(frozen=True)
class Window:
    """The velocity box Vm ∩ Vd: [v_lo, v_hi] x [w_lo, w_hi]."""

    v_lo: float
    v_hi: float
    w_lo: float
    w_hi: float


def velocity_limits(lim: RobotLimits) -> Window:
    """Vm of (22): the base's own speed range."""
    return Window(lim.min_speed_mps, lim.max_speed_mps, -lim.max_yaw_rate_rps, lim.max_yaw_rate_rps)


def dynamic_window(v: float, w: float, lim: RobotLimits, dt: float) -> Window:
    """Vd of (23) intersected with Vm of (22).

    Speeding up uses the acceleration (va, ωa), slowing down the braking limits (vb, ωb). A yaw rate
    toward zero is a deceleration, so the side of the window nearer zero uses ωb.
    """
    vm = velocity_limits(lim)
    v_lo, v_hi = v - lim.max_decel_mps2 * dt, v + lim.max_accel_mps2 * dt
    if w >= 0:
        w_lo, w_hi = w - lim.max_yaw_decel_rps2 * dt, w + lim.max_yaw_accel_rps2 * dt
    else:
        w_lo, w_hi = w - lim.max_yaw_accel_rps2 * dt, w + lim.max_yaw_decel_rps2 * dt
    v_lo, v_hi = _clip_range(v_lo, v_hi, vm.v_lo, vm.v_hi)
    w_lo, w_hi = _clip_range(w_lo, w_hi, vm.w_lo, vm.w_hi)
    return Window(v_lo, v_hi, w_lo, w_hi)


def _clip_range(lo: float, hi: float, bound_lo: float, bound_hi: float) -> tuple[float, float]:
    # A measured velocity outside Vm (odometry noise) still yields a non-empty window.
    lo, hi = max(lo, bound_lo), min(hi, bound_hi)
    if lo > hi:
        lo = hi = min(max(lo, bound_lo), bound_hi)
    return lo, hi


def sample(win: Window, nv: int, nw: int) -> tuple[np.ndarray, np.ndarray]:
    """nv x nw velocity pairs spread over the window, flattened (v-major). ω = 0 and v = 0 are
    put in exactly when the window holds them, so that driving straight and stopping are options."""
    vs = np.linspace(win.v_lo, win.v_hi, nv)
    ws = np.linspace(win.w_lo, win.w_hi, nw)
    for arr, lo, hi in ((vs, win.v_lo, win.v_hi), (ws, win.w_lo, win.w_hi)):
        if lo <= 0.0 <= hi:
            arr[np.argmin(np.abs(arr))] = 0.0
    v, w = np.meshgrid(vs, ws, indexing="ij")
    return v.ravel(), w.ravel()


def rollout(v: np.ndarray, w: np.ndarray, dt: float, steps: int) -> np.ndarray:
    """Poses (N, steps + 1, 3) in the robot frame under constant (v, ω), formula (21) with vy = 0:
    x += v·cos θ·Δt, y += v·sin θ·Δt, θ += ω·Δt (the heading of the step's start, as printed)."""
    n = v.shape[0]
    theta = w[:, None] * (np.arange(steps + 1) * dt)[None, :]
    step = v[:, None] * dt
    poses = np.empty((n, steps + 1, 3))
    poses[:, 0, :2] = 0.0
    np.cumsum(step * np.cos(theta[:, :-1]), axis=1, out=poses[:, 1:, 0])
    np.cumsum(step * np.sin(theta[:, :-1]), axis=1, out=poses[:, 1:, 1])
    poses[:, :, 2] = theta
    return poses


def brake_command(v: float, w: float, lim: RobotLimits, dt: float,
                  keep_curvature: bool = False) -> tuple[float, float]:
    """One period of full braking: v → max(0, v − vb·Δt), |ω| → max(0, |ω| − ωb·Δt).

    keep_curvature: ω falls with v (ω/v kept, within ωb), so the robot stops on the arc it is on,
    the arc the last step found free for the whole horizon; straightening out instead can run a
    turning robot into what the arc was bending round."""
    v_next = max(0.0, v - lim.max_decel_mps2 * dt) if v >= 0 else min(0.0, v + lim.max_decel_mps2 * dt)
    w_next = np.sign(w) * max(0.0, abs(w) - lim.max_yaw_decel_rps2 * dt)
    if keep_curvature and v > 0.0:
        w_next = float(np.clip(w * v_next / v, w - lim.max_yaw_decel_rps2 * dt, w + lim.max_yaw_decel_rps2 * dt))
    return float(v_next), float(w_next)


def approach_speed(pose, goal, reach_m: float, lim: RobotLimits, radius_m: float) -> float:
    """The goal approach rule: the highest speed from which the robot can still get into the goal.

    - Braking: v ≤ sqrt(2·vb·(d − reach)), so that it can stop at the goal as at an obstacle.
    - Turning, within radius_m of the goal: the arc tangent to the heading through the goal has
      radius d / (2·sin|α|) (α the bearing of the goal off the heading); v ≤ ωmax · that radius, so
      the goal lies inside the tightest turn the speed allows instead of on an orbit round it. With
      the goal behind (|α| > 90°) the cap is 0: turn in place first.
    """
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    d = math.hypot(dx, dy)
    cap = math.sqrt(2.0 * lim.max_decel_mps2 * max(d - reach_m, 0.0))
    if d <= radius_m:
        alpha = abs(math.remainder(math.atan2(dy, dx) - pose[2], 2.0 * math.pi))
        if alpha > 0.5 * math.pi:
            return 0.0
        if alpha > 1e-9:
            cap = min(cap, lim.max_yaw_rate_rps * d / (2.0 * math.sin(alpha)))
    return cap


def escape_rollout(v: np.ndarray, w: np.ndarray, lim: RobotLimits, dt: float, steps: int) -> np.ndarray:
    """Positions (N, steps + 1, 2) in the robot frame when each candidate (v, ω) is held one period
    and the base then accelerates at va up to vmax at the same turn rate: the way out of a mover's
    lane that a constant-speed rollout from a slow start does not show."""
    k = np.arange(steps)
    speed = np.minimum(lim.max_speed_mps, np.maximum(v, 0.0)[:, None] + lim.max_accel_mps2 * dt * k[None, :])
    theta = w[:, None] * (k * dt)[None, :]
    xy = np.zeros((v.shape[0], steps + 1, 2))
    np.cumsum(speed * dt * np.cos(theta), axis=1, out=xy[:, 1:, 0])
    np.cumsum(speed * dt * np.sin(theta), axis=1, out=xy[:, 1:, 1])
    return xy


def brake_rollout(v: float, w: float, lim: RobotLimits, dt: float, steps: int,
                  keep_curvature: bool = False) -> np.ndarray:
    """Poses (steps + 1, 3) in the robot frame while braking at the limits from (v, ω)."""
    poses = np.zeros((steps + 1, 3))
    for k in range(steps):
        v, w = brake_command(v, w, lim, dt, keep_curvature)
        x, y, th = poses[k]
        poses[k + 1] = (x + v * np.cos(th) * dt, y + v * np.sin(th) * dt, th + w * dt)
    return poses


def braking_path(local: np.ndarray, v: np.ndarray, dt: float, decel_mps2: float,
                 extra_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Robot-frame positions (N, K + 1, 2) and their times (K + 1,) while each candidate is held one
    period, braked to a halt at decel_mps2 along its own arc and then stands for extra_s.

    Taken from the constant-(v, ω) rollout `local` (N, T + 1, 3) at the nearest step of the arc
    length travelled (the braking arc lies within the 3 s rollout below 2.3 m/s)."""
    t1 = local.shape[1] - 1
    vv = np.maximum(v, 0.0)
    stop_s = dt + float(vv.max(initial=0.0)) / decel_mps2
    k = int(math.ceil((stop_s + extra_s) / dt))
    tau = dt * np.arange(k + 1)
    tb = np.minimum(np.maximum(tau[None, :] - dt, 0.0), (vv / decel_mps2)[:, None])  # braking time
    arc = vv[:, None] * np.minimum(tau, dt)[None, :] + vv[:, None] * tb - 0.5 * decel_mps2 * tb * tb
    step = np.where(vv > 0, vv * dt, 1.0)[:, None]
    idx = np.clip(np.rint(arc / step), 0, t1).astype(np.intp)
    xy = np.stack((np.take_along_axis(local[..., 0], idx, axis=1),
                   np.take_along_axis(local[..., 1], idx, axis=1)), axis=-1)
    return xy, tau


def to_world(poses: np.ndarray, pose: tuple[float, float, float]) -> np.ndarray:
    """Robot-frame poses (..., 3) onto the world pose (x, y, θ)."""
    x0, y0, th0 = pose
    c, s = np.cos(th0), np.sin(th0)
    out = np.empty_like(poses)
    out[..., 0] = x0 + c * poses[..., 0] - s * poses[..., 1]
    out[..., 1] = y0 + s * poses[..., 0] + c * poses[..., 1]
    out[..., 2] = np.mod(th0 + poses[..., 2] + np.pi, 2.0 * np.pi) - np.pi
    return out


def point_clearance(query: np.ndarray, points: np.ndarray, reach_m: float, res_m: float,
                    refine_below_m: float = 0.0) -> np.ndarray:
    """Distance (same shape as query[..., 0]) from each query point to the nearest of `points`,
    both (.., 2) in one frame; np.inf where no point lies within `reach_m`.

    A local distance field instead of N x T x P distances: the points are rasterised into a grid
    over the query's bounding box padded by reach_m, an exact Euclidean distance transform finds
    each cell's nearest occupied cell, and the distance is taken to the actual lidar point kept in
    that cell. The answer is always the distance to a real point, so never below the truth; it
    can exceed it (by up to 2·√2·res_m) near ties between cells. Queries nearer than
    refine_below_m are refined over the points of the 3 x 3 neighbouring cells' nearest cells,
    which brings the excess to about res_m / 2 (tested), inside the safety margin.
    """
    flat = query.reshape(-1, 2)
    if points.shape[0] == 0 or flat.shape[0] == 0:
        return np.full(query.shape[:-1], np.inf)
    # per column: numpy reduces an (N, 2) array along axis 0 about 30x slower than each column alone
    xs, ys = flat[:, 0], flat[:, 1]
    lo = np.array([xs.min(), ys.min()]) - reach_m
    hi = np.array([xs.max(), ys.max()]) + reach_m
    keep = (points[:, 0] >= lo[0]) & (points[:, 0] <= hi[0]) & (points[:, 1] >= lo[1]) & (points[:, 1] <= hi[1])
    pts = points[keep]
    if pts.shape[0] == 0:
        return np.full(query.shape[:-1], np.inf)
    # One ring of empty cells round the grid lets the 3 x 3 refinement index without bounds checks.
    nx, ny = (np.ceil((hi - lo) / res_m).astype(int) + 3).tolist()
    origin = lo - res_m
    cells = ((pts - origin) / res_m).astype(int)  # non-negative, so truncation is floor
    owner = np.full(nx * ny, -1, dtype=np.intp)
    owner[cells[:, 0] * ny + cells[:, 1]] = np.arange(pts.shape[0])
    _, nearest = ndimage.distance_transform_edt((owner < 0).reshape(nx, ny), return_indices=True)
    nearest_owner = owner[(nearest[0] * ny + nearest[1]).ravel()]  # the point kept in each cell's nearest cell
    q = ((flat - origin) / res_m).astype(int)
    lin = q[:, 0] * ny + q[:, 1]
    px, py = pts[:, 0], pts[:, 1]
    hit = nearest_owner[lin]
    d = np.hypot(flat[:, 0] - px[hit], flat[:, 1] - py[hit])
    close = np.flatnonzero(d < refine_below_m)
    if close.size:
        fx, fy, lc = flat[close, 0], flat[close, 1], lin[close]
        best = d[close] ** 2
        for off in (-ny - 1, -ny, -ny + 1, -1, 1, ny - 1, ny, ny + 1):
            h = nearest_owner[lc + off]
            best = np.minimum(best, (fx - px[h]) ** 2 + (fy - py[h]) ** 2)
        d[close] = np.sqrt(best)
    d[d > reach_m] = np.inf
    return d.reshape(query.shape[:-1])


def free_length(clearance: np.ndarray, v: np.ndarray, dt: float, margin_m: float, with_index: bool = False,
                slack_m: float = 0.0, floor_m: float = 0.0):
    """Arc length (N,) a rollout runs before its first contact, +inf when it has none in the horizon.

    clearance (N, T + 1) is the surface clearance per pose. A pose is a contact when it is within
    margin_m and nearer than the current pose, so that a robot already inside the margin may still
    turn in place or move away; slack_m lets it, inside the margin, also pass along something that
    much nearer than now (a doorway's jamb), but never within floor_m. A robot already within floor_m
    (braked to a halt there, or put there) may not come any nearer, but may still move away or keep
    its distance: "never within floor_m" alone left it only turning in place, every pose of a move
    off being within floor_m too, and it stood there with "ok" at v = 0 (chaos run 27, 0.046 m off a
    wall; 0.045 m off a disc of paper-s1). The free length stops at the last pose before the contact.
    with_index: also the index (N,) of the last pose before the contact (T when there is none).
    """
    now, later = clearance[:, :1], clearance[:, 1:]
    nearer = later < now - 1e-9
    hit = (later <= margin_m) & ((later < now - max(slack_m, 1e-9)) | ((later <= floor_m) & nearer))
    first = np.argmax(hit, axis=1)
    any_hit = hit.any(axis=1)
    free = np.where(any_hit, np.abs(v) * dt * first, np.inf)
    if with_index:
        return free, np.where(any_hit, first, later.shape[1])
    return free


def admissible(v: np.ndarray, w: np.ndarray, free_m: np.ndarray, lim: RobotLimits) -> np.ndarray:
    """Va of (24): v ≤ sqrt(2·Dis·vb) and |ω| ≤ sqrt(2·Dis_θ·ωb).

    Dis is read as in Fox, Burgard and Thrun's DWA: the distance along the trajectory to the
    nearest obstacle on it (free_length), so the robot can brake to a halt before it. The angular
    condition takes Dis_θ = |ω|·Dis/v, the turn made along that distance; a rotation in place
    cannot bring a disc nearer anything and is not bound by it.
    """
    d = np.maximum(free_m, 0.0)
    ok_v = v <= np.sqrt(2.0 * d * lim.max_decel_mps2) + 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        d_theta = np.where(v > 0, np.abs(w) * d / np.where(v > 0, v, 1.0), np.inf)
        ok_w = (np.abs(w) <= np.sqrt(2.0 * d_theta * lim.max_yaw_decel_rps2) + 1e-12) | (v <= 0.0) | (w == 0.0)
    return ok_v & ok_w
