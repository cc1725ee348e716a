"""A lidar-only tracker of moving obstacles (ours, not the paper's: IDWA treats every return as static).

    tracker = Tracker(TrackerConfig())
    seen = tracker.update(stamp_s, pose, returns)     # pose (x, y, θ) from odometry, returns of density.py
    seen.moving                                       # [MovingObstacle(center, radius, velocity, track_id)]
    seen.moving_mask                                  # (P,) bool: the returns that belong to a moving track

One update reads top to bottom: returns to the world frame, segmentation into clusters (a break
where neighbouring returns are further apart than the beam spacing allows), one center per cluster
(the centroid pushed away from the sensor by a share of the half-width, so that the center of a disc
or a box face stays put while the viewpoint moves), nearest-center association with a gate, and a
least-squares velocity over each track's recent centers. A track is moving only when, over several
scans, its speed is above the threshold, its centers lie on a straight constant-speed line and its
width is stable: the drift of a static object's visible side as the robot drives by is neither.

Pure: no clock (time is the scan stamps), no ground truth, deterministic.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from wolfnav.controller.density import Returns
from wolfnav.errors import InputError
from wolfnav.params import param


@dataclass(frozen=True)
class TrackerConfig:
    join_m: float = param(0.15, "neighbouring returns closer than this (or than join_beams spacings) are one cluster")
    join_beams: float = param(2.5, "... in beam spacings at their range (r·Δθ), for sparse far returns")
    min_points: int = param(3, "fewer returns: noise, not tracked")
    max_width_m: float = param(1.5, "wider clusters (walls, large obstacles) stay static")
    center_push: float = param(0.7, "center = centroid + this · half-width away from the sensor")
    gate_m: float = param(0.35, "a cluster further than this from a track's predicted center is not that track")
    split_margin_m: float = param(0.1, "a merged cluster's returns this near a moving track's predicted disc are cut out as its own")
    width_jump_m: float = param(0.3, "a width change beyond this is another object (or a merge): new track")
    history: int = param(15, "centers kept per track for the velocity fit (1.5 s at 10 Hz)")
    min_scans: int = param(5, "scans in the fit before a track may be called moving")
    min_speed_mps: float = param(0.15, "slower tracks are static")
    max_speed_mps: float = param(2.0, "faster: an association error, not an obstacle")
    max_residual_m: float = param(0.05, "RMS off the fitted constant-velocity line, above: not consistent")
    max_width_spread_m: float = param(0.3, "width range over the history, above: the visible side is changing")
    confirm_scans: int = param(3, "consecutive consistent fits before moving; as many slow ones to drop it")
    fast_scans: int = param(3, "a young track (< min_scans) may be moving on a consistent fit of this many scans ...")
    fast_free_scans: int = param(1, "... when this many of them took space seen free before")
    fast_lag_s: float = param(0.2, "with no scan free_lag_s old yet (a fresh tracker), one this old says what was free")
    coast_scans: int = param(10, "inconsistent fits a moving track keeps its last velocity through")
    free_lag_s: float = param(0.5, "the scan this long ago says which space was free")
    free_margin_m: float = param(0.1, "a return this much short of that scan's beam takes space seen free")
    free_points: int = param(2, "... at least this many inner returns of a cluster")
    free_fraction: float = param(0.1, "... and this share of them")
    free_scans: int = param(2, "of the last min_scans scans, before a track may be called moving")
    occlusion_m: float = param(0.1, "a neighbouring beam this much nearer hides part of a cluster")
    lost_after_s: float = param(0.5, "a track unseen this long is forgotten")
    radius_pad_m: float = param(0.05, "added to the predicted disc's radius (centre and velocity error)")
    circle_rms_m: float = param(0.01, "returns this close to a circle (RMS) give its center (a disc's), see circle_centers")

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"must be a finite number, got {value!r}", field=f"tracking.{f.name}")
            if value < 0:
                raise InputError(f"must not be negative, got {value}", field=f"tracking.{f.name}")
        for name in ("min_points", "history", "min_scans", "confirm_scans", "coast_scans", "free_points", "free_scans",
                     "fast_scans", "fast_free_scans"):
            if int(getattr(self, name)) != getattr(self, name) or getattr(self, name) < 1:
                raise InputError("must be an integer >= 1", field=f"tracking.{name}")
        if self.min_scans > self.history:
            raise InputError("must not exceed history", field="tracking.min_scans")
        if self.fast_scans < 2:
            raise InputError("must be at least 2 (a velocity needs two centers)", field="tracking.fast_scans")


@dataclass(frozen=True)
class MovingObstacle:
    center: tuple[float, float]  # m, world (odom) frame, at the scan's stamp
    radius_m: float  # a disc round the visible returns, padded
    velocity: tuple[float, float]  # m/s, world frame
    track_id: int
    speed_sigma_mps: float = 0.0  # standard error of the fitted velocity (the fit's RMS over the time spread)


@dataclass
class Observation:
    moving: list[MovingObstacle]
    moving_mask: np.ndarray  # (P,) bool over the returns passed in
    clusters: int  # tracked-size clusters in this scan


@dataclass
class _Track:
    track_id: int
    t: list[float] = field(default_factory=list)
    c: list[tuple[float, float]] = field(default_factory=list)
    width: list[float] = field(default_factory=list)
    radius_m: float = 0.0
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))
    good: int = 0  # consecutive consistent fits (positive) / failed ones while moving
    bad: int = 0
    coast: int = 0  # consecutive inconsistent fits while moving
    swept: list[bool] = field(default_factory=list)  # per kept scan: it took space seen free before
    moving: bool = False
    rms_m: float = 0.0  # of the last fit
    sigma_mps: float = 0.0  # the velocity's standard error in that fit

    def predicted(self, t: float) -> np.ndarray:
        return np.asarray(self.c[-1]) + self.velocity * (t - self.t[-1])


class Tracker:
    def __init__(self, config: TrackerConfig | None = None):
        self.config = config or TrackerConfig()
        self.reset()

    def reset(self) -> None:
        self._tracks: list[_Track] = []
        self._past: list = []  # recent scans: (stamp, points, world bearings, sensor xy, ranges)
        self._next_id = 0
        self._last_t: float | None = None
        self.scans = 0  # scans since the reset: the controller drives slower while there are few

    def update(self, stamp_s: float, pose, ret: Returns) -> Observation:
        cfg = self.config
        if self._last_t is not None and stamp_s < self._last_t:
            self.reset()  # time went back: a new run or a replay restarted
        if self._last_t is not None and stamp_s == self._last_t:
            return self._observe_again(pose, ret)
        self._last_t = stamp_s
        self.scans += 1
        seg = segment(ret, cfg.join_m, cfg.join_beams)
        xy = world_points(ret, pose)
        seg = self._split_merged(stamp_s, xy, seg)
        centers, widths, radii, members, hidden = cluster_shapes(xy, ret.ranges, ret.bearings, seg,
                                                                 np.asarray(pose[:2], float), cfg)
        swept = self._swept(stamp_s, xy, members, centers.shape[0])
        self._past.append((stamp_s, xy, ret.bearings + pose[2], np.asarray(pose[:2], float), ret.ranges))
        while len(self._past) > 2 and self._past[1][0] <= stamp_s - cfg.free_lag_s:
            self._past.pop(0)
        self._associate(stamp_s, centers, widths, radii, hidden, swept)
        return self._observation(stamp_s, centers, members, xy.shape[0])

    def _split_merged(self, t: float, xy: np.ndarray, labels: np.ndarray) -> np.ndarray:
        """Labels with each moving track's returns cut out of a cluster it has merged into.

        Two objects side by side in the scan (a box passing a disc, a mover in front of a wall) are
        one cluster to `segment`; its center and width are neither's, so the moving track is not
        associated and drops out (paper-dyn-2: paper-s2's box merged with the patrolling disc,
        went "static", and drove into a robot halted by its face). So before the clusters are
        measured, the returns within split_margin_m of a moving track's predicted disc become a
        cluster of their own, when the cluster they are in is wider than the track by more than
        width_jump_m. Not the association gate (0.35 m): cut out with the mover's, the returns of
        a wall or disc that near it would be associated with the moving track and left out of the
        static field."""
        cfg = self.config
        movers = [k for k in self._tracks if k.moving and k.t]
        if not movers or labels.size == 0:
            return labels
        labels = labels.copy()
        next_label = int(labels.max()) + 1
        for k in movers:
            c = k.predicted(t)
            near = np.hypot(xy[:, 0] - c[0], xy[:, 1] - c[1]) <= k.radius_m + cfg.split_margin_m
            if not near.any():
                continue
            for lab in np.unique(labels[near]):
                member = labels == lab  # counted now: an earlier mover's cut may have made this label
                inside = near & member
                pts = xy[member]
                span = float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0))))
                if span <= k.width[-1] + cfg.width_jump_m or inside.sum() == member.sum():
                    continue  # the track's own cluster, or all of it is the track's
                labels[inside] = next_label
                next_label += 1
        return labels

    def _swept(self, t: float, xy: np.ndarray, members: np.ndarray, k: int) -> np.ndarray:
        """Per cluster (K,): whether some of its returns lie where a beam of the
        scan free_lag_s ago passed through to something further: space seen free then is taken now.
        A static object, however the viewpoint moved, is only ever seen where it was, or hidden."""
        cfg = self.config
        out = np.zeros(k, dtype=bool)
        old = [p for p in self._past if p[0] <= t - cfg.free_lag_s]
        if not old:  # a fresh tracker: the oldest scan, if old enough for a mover to have left its place
            old = [p for p in self._past[:1] if p[0] <= t - cfg.fast_lag_s + 1e-6]
        if not old or k == 0:
            return out
        _, _, ob, opos, orng = old[-1]
        if ob.size < 2:
            return out
        inc = float(np.diff(ob).min())
        idx = np.flatnonzero(members >= 0)
        if idx.size == 0:
            return out
        dx, dy = xy[idx, 0] - opos[0], xy[idx, 1] - opos[1]
        dist = np.hypot(dx, dy)
        # the old beam nearest each point's bearing from the old pose (bearings unwrapped from ob[0])
        b = ob[0] + np.mod(np.arctan2(dy, dx) - ob[0], 2.0 * np.pi)
        j = np.clip(np.searchsorted(ob, b), 1, ob.size - 1)
        j = np.where(np.abs(ob[j - 1] - b) < np.abs(ob[j] - b), j - 1, j)
        # that beam and its neighbours all passed it (one missing: it went on to its range limit);
        # the neighbours keep a static surface's grazing edge from reading as seen through
        beyond = np.full(idx.size, np.inf)
        for jj in (j - 1, j, j + 1):
            jj = np.clip(jj, 0, ob.size - 1)
            beyond = np.minimum(beyond, np.where(np.abs(ob[jj] - b) <= 1.6 * inc, orng[jj], np.inf))
        # a missing return says "free up to the range limit" (the old scan's longest return stands for it)
        seen = (beyond > dist + cfg.free_margin_m) & (dist + cfg.free_margin_m < orng.max())
        hits = np.bincount(members[idx], seen.astype(float), k)
        total = np.bincount(members[idx], None, k)
        return (hits >= cfg.free_points) & (hits >= cfg.free_fraction * np.maximum(total, 1))

    # -- steps ----------------------------------------------------------------------------

    def _associate(self, t: float, centers: np.ndarray, widths: np.ndarray, radii: np.ndarray,
                   hidden: np.ndarray, swept: np.ndarray) -> None:
        cfg = self.config
        self._tracks = [k for k in self._tracks if t - k.t[-1] <= cfg.lost_after_s]
        self._match = np.full(centers.shape[0], -1)
        if self._tracks and centers.shape[0]:
            pred = np.array([k.predicted(t) for k in self._tracks])
            d = np.hypot(pred[:, None, 0] - centers[None, :, 0], pred[:, None, 1] - centers[None, :, 1])
            wk = np.array([k.width[-1] for k in self._tracks])
            d[(d > cfg.gate_m) | (np.abs(wk[:, None] - widths[None, :]) > cfg.width_jump_m)] = np.inf
            # greedy nearest pairs first: deterministic, one cluster per track
            for flat in np.argsort(d, axis=None, kind="stable"):
                i, j = divmod(int(flat), d.shape[1])
                if not np.isfinite(d[i, j]):
                    break
                if self._match[j] >= 0 or any(self._match == i):
                    continue
                self._match[j] = i
        tracks = list(self._tracks)
        for j in range(centers.shape[0]):
            if self._match[j] < 0:
                tracks.append(_Track(self._next_id))
                self._match[j] = len(tracks) - 1
                self._next_id += 1
            k = tracks[self._match[j]]
            # Partly hidden and narrower than it was seen: its center is not its own. A moving track
            # coasts, a static one skips the scan. As wide as before: its visible side is all there.
            if hidden[j] and k.t and widths[j] < max(k.width) - cfg.width_jump_m / 3:
                if k.moving:
                    k.c.append(tuple(map(float, k.predicted(t))))
                    k.t.append(t)
                    k.width.append(k.width[-1])
                    del k.t[:-cfg.history], k.c[:-cfg.history], k.width[:-cfg.history]
                    k.coast += 1
                    k.moving = k.coast <= cfg.coast_scans
                    continue
                continue  # a static track skips it: its unhidden centers are the ones to fit
            k.t.append(t)
            k.c.append((float(centers[j, 0]), float(centers[j, 1])))
            k.width.append(float(widths[j]))
            k.radius_m = float(radii[j]) + cfg.radius_pad_m
            k.swept = (k.swept + [bool(swept[j])])[-cfg.history:]
            del k.t[:-cfg.history], k.c[:-cfg.history], k.width[:-cfg.history]
            self._judge(k)
        self._tracks = tracks

    def _judge(self, k: _Track) -> None:
        """Fit a constant velocity to the track's centers (all kept, else the last min_scans: a turn
        or a reversal); moving after confirm_scans consistent fits above the speed threshold.

        A moving track whose fit goes inconsistent (its visible side changing as the robot passes
        close) keeps its last consistent velocity for up to coast_scans; a consistent fit below
        the threshold (it stopped) ends it after confirm_scans."""
        cfg = self.config
        if len(k.t) < cfg.min_scans:
            self._judge_young(k)
            return
        swept = sum(k.swept[-cfg.min_scans:]) >= cfg.free_scans  # it takes space seen free before
        if not (swept or k.moving):
            k.good = 0
            return  # nothing to decide: it can only become moving after taking space seen free
        fit = self._fit(k, len(k.t))
        if fit is None or not fit[2]:
            short = self._fit(k, cfg.min_scans)
            if short is not None and short[2]:
                fit = short
                del k.t[:-cfg.min_scans], k.c[:-cfg.min_scans], k.width[:-cfg.min_scans]
        if fit is None:
            return
        vel, rms, steady, sigma = fit
        k.rms_m = rms
        speed = float(np.hypot(*vel))
        if steady and cfg.min_speed_mps < speed < cfg.max_speed_mps:
            k.velocity, k.sigma_mps = vel, sigma
            k.good, k.bad, k.coast = k.good + 1, 0, 0
            k.moving = k.moving or k.good >= cfg.confirm_scans
        elif steady and speed <= cfg.min_speed_mps:
            k.good, k.bad = 0, k.bad + 1
            if not k.moving or k.bad >= cfg.confirm_scans:
                k.moving, k.velocity = False, vel
        else:
            k.good, k.coast = 0, k.coast + 1
            if not k.moving or k.coast > cfg.coast_scans:
                k.moving, k.velocity = False, vel

    def _judge_young(self, k: _Track) -> None:
        """A track of fewer than min_scans scans (one just come into view, or any after a restart):
        moving at once on a consistent fit over fast_scans or more when fast_free_scans of its
        scans took space seen free before; the free-space test is what keeps static objects
        static (see _swept), the longer rules of _judge take over at min_scans."""
        cfg = self.config
        if not (k.moving or sum(k.swept) >= cfg.fast_free_scans):
            return
        fit = self._fit(k, len(k.t), cfg.fast_scans)
        if fit is None:
            return
        vel, rms, steady, sigma = fit
        if steady and cfg.min_speed_mps < float(np.hypot(*vel)) < cfg.max_speed_mps:
            k.velocity, k.sigma_mps, k.rms_m, k.moving = vel, sigma, rms, True
        elif not k.moving:
            k.velocity = vel  # not moving: only the association's prediction reads it

    def _fit(self, k: _Track, n: int, min_n: int | None = None):
        """(velocity (2,), RMS off the line, steady: enough scans (min_n, else min_scans), small RMS,
        stable width, the velocity's standard error) or None.
        Least squares over at most `history` points: plain floats are quicker than numpy here."""
        cfg = self.config
        if len(k.t) < max(n, 2):
            return None
        ts, cs = k.t[-n:], k.c[-n:]
        tm = sum(ts) / n
        xm = sum(c[0] for c in cs) / n
        ym = sum(c[1] for c in cs) / n
        var = sum((t - tm) ** 2 for t in ts)
        if var <= 0:
            return None
        vx = sum((t - tm) * (c[0] - xm) for t, c in zip(ts, cs)) / var
        vy = sum((t - tm) * (c[1] - ym) for t, c in zip(ts, cs)) / var
        sq = sum((c[0] - xm - (t - tm) * vx) ** 2 + (c[1] - ym - (t - tm) * vy) ** 2 for t, c in zip(ts, cs))
        rms = math.sqrt(sq / n)
        w = k.width[-n:]
        steady = (n >= (cfg.min_scans if min_n is None else min_n) and rms <= cfg.max_residual_m
                  and max(w) - min(w) <= cfg.max_width_spread_m)
        return np.array([vx, vy]), rms, steady, rms / math.sqrt(var)

    def _observation(self, t: float, centers: np.ndarray, members: np.ndarray, n_points: int) -> Observation:
        moving, mask = [], np.zeros(n_points, dtype=bool)
        for j in range(centers.shape[0]):
            k = self._tracks[self._match[j]]
            if k.moving:
                c = k.c[-1]
                moving.append(MovingObstacle(c, k.radius_m, (float(k.velocity[0]), float(k.velocity[1])), k.track_id,
                                             float(k.sigma_mps)))
                mask |= members == j
        self._last_obs = Observation(moving, mask, int(centers.shape[0]))
        return self._last_obs

    def _observe_again(self, pose, ret: Returns) -> Observation:
        """The same stamp twice (a held step, a benchmark): no new evidence, the last answer."""
        obs = self._last_obs
        if obs.moving_mask.shape[0] != ret.ranges.shape[0]:
            return Observation([], np.zeros(ret.ranges.shape[0], dtype=bool), 0)
        return obs


def world_points(ret: Returns, pose) -> np.ndarray:
    """The returns (P, 2) in the world frame of the pose (x, y, θ)."""
    x, y, th = pose
    a = ret.bearings + th
    return np.column_stack((x + ret.ranges * np.cos(a), y + ret.ranges * np.sin(a)))


def segment(ret: Returns, join_m: float, join_beams: float) -> np.ndarray:
    """Cluster label (P,) per return: neighbours in beam order within max(join_m, join_beams·r·Δθ)
    (a range jump or a Euclidean gap breaks a cluster); across ±π for a full-turn scan."""
    n = ret.ranges.shape[0]
    if n == 0:
        return np.zeros(0, dtype=int)
    r, b = ret.ranges, ret.bearings
    if ret.circular:
        r2, b2 = np.append(r, r[0]), np.append(b, b[0] + 2.0 * np.pi)
    else:
        r2, b2 = r, b
    db = np.diff(b2)
    inc = float(db.min()) if db.size else 0.0  # the beam spacing (missing beams only widen gaps)
    gap = np.sqrt(np.maximum(r2[:-1] ** 2 + r2[1:] ** 2 - 2.0 * r2[:-1] * r2[1:] * np.cos(db), 0.0))
    limit = np.maximum(join_m, join_beams * np.minimum(r2[:-1], r2[1:]) * inc)
    # missing beams between two returns (no return: open space there) break a cluster too
    brk = (gap > limit) | (db > 1.5 * inc)
    labels = np.concatenate(([0], np.cumsum(brk[:n - 1])))
    if ret.circular and labels[-1] > 0 and not brk[-1]:
        labels[labels == labels[-1]] = 0  # the cluster across ±π is one object
    return labels


def cluster_shapes(xy: np.ndarray, ranges: np.ndarray, bearings: np.ndarray, labels: np.ndarray,
                   sensor: np.ndarray, cfg: TrackerConfig):
    """Per trackable cluster (few points excluded, wide ones excluded): center (K, 2), width (K,),
    radius (K,) round its returns from the center, a member index (P,) (-1: not trackable) and
    whether it is partly hidden (K,)."""
    if labels.size == 0:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.full(0, -1), np.zeros(0, dtype=bool)
    nl = int(labels.max()) + 1
    count = np.bincount(labels, minlength=nl)
    cx = np.bincount(labels, xy[:, 0], nl) / np.maximum(count, 1)
    cy = np.bincount(labels, xy[:, 1], nl) / np.maximum(count, 1)
    # width: the spread across the line of sight through the centroid (the silhouette the sensor sees)
    lx, ly = cx - sensor[0], cy - sensor[1]
    ln = np.maximum(np.hypot(lx, ly), 1e-9)
    across = (xy[:, 0] - cx[labels]) * (-ly / ln)[labels] + (xy[:, 1] - cy[labels]) * (lx / ln)[labels]
    hi, lo = np.full(nl, -np.inf), np.full(nl, np.inf)
    np.maximum.at(hi, labels, across)
    np.minimum.at(lo, labels, across)
    width = hi - lo
    half = 0.5 * width
    keep = (count >= cfg.min_points) & (width <= cfg.max_width_m)
    occluded = _occluded(ranges, bearings, labels, nl, cfg.occlusion_m)
    ids = np.flatnonzero(keep)
    ux, uy = cx[ids] - sensor[0], cy[ids] - sensor[1]
    un = np.maximum(np.hypot(ux, uy), 1e-9)
    push = cfg.center_push * half[ids]
    centers = np.column_stack((cx[ids] + ux / un * push, cy[ids] + uy / un * push))
    remap = np.full(nl, -1)
    remap[ids] = np.arange(ids.size)
    members = remap[labels]
    ok = members >= 0
    # A cluster whose returns lie on a circle (a disc, a leg, a person) has that circle's center: exact
    # whichever beams hit it, where the pushed centroid jumps by a beam's share as beams come and go
    # (0.3 m/s read as 0.4 from 3 scans); faces and corners fit no circle and keep the pushed centroid.
    fit = circle_centers(xy[ok], members[ok], ids.size, centers, sensor, cfg)
    centers[fit[0]] = fit[1]
    rad = np.zeros(ids.size)
    np.maximum.at(rad, members[ok], np.hypot(xy[ok, 0] - centers[members[ok], 0], xy[ok, 1] - centers[members[ok], 1]))
    return centers, width[ids], rad, members, occluded[ids]


def circle_centers(xy: np.ndarray, members: np.ndarray, k: int, near: np.ndarray, sensor: np.ndarray,
                   cfg: TrackerConfig) -> tuple[np.ndarray, np.ndarray]:
    """Clusters (indices) whose returns fit a circle (Kasa's algebraic fit, all clusters at once) and
    those circles' centers: at least 4 returns, radius up to max_width_m / 2, RMS off the circle
    within circle_rms_m, the center behind the visible arc (further from the sensor than `near`)."""
    if k == 0:
        return np.zeros(0, dtype=np.intp), np.zeros((0, 2))
    n = np.bincount(members, minlength=k).astype(float)
    mx, my = (np.bincount(members, xy[:, i], k) / np.maximum(n, 1) for i in (0, 1))
    x, y = xy[:, 0] - mx[members], xy[:, 1] - my[members]  # about each centroid: well conditioned
    z = x * x + y * y
    s = {name: np.bincount(members, val, k) for name, val in
         (("xx", x * x), ("xy", x * y), ("yy", y * y), ("xz", x * z), ("yz", y * z), ("z", z))}
    # with centred x, y (Σx = Σy = 0) the normal equations of x² + y² = a·x + b·y + c split:
    det = s["xx"] * s["yy"] - s["xy"] ** 2
    good = (n >= 4) & (det > 1e-12)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(good, (s["xz"] * s["yy"] - s["yz"] * s["xy"]) / det, 0.0)
        b = np.where(good, (s["yz"] * s["xx"] - s["xz"] * s["xy"]) / det, 0.0)
        c = s["z"] / np.maximum(n, 1)
        r = np.sqrt(np.maximum(c + 0.25 * (a * a + b * b), 0.0))
    ox, oy = 0.5 * a, 0.5 * b
    res = np.hypot(x - ox[members], y - oy[members]) - r[members]
    rms = np.sqrt(np.bincount(members, res * res, k) / np.maximum(n, 1))
    center = np.column_stack((mx + ox, my + oy))
    behind = (np.hypot(center[:, 0] - sensor[0], center[:, 1] - sensor[1])
              > np.hypot(near[:, 0] - sensor[0], near[:, 1] - sensor[1]) - r)
    keep = np.flatnonzero(good & (r <= 0.5 * cfg.max_width_m) & (rms <= cfg.circle_rms_m) & behind)
    return keep, center[keep]


def _occluded(r: np.ndarray, b: np.ndarray, labels: np.ndarray, nl: int, margin_m: float) -> np.ndarray:
    """Per cluster: a neighbouring beam just past one of its ends returns nearer (by margin_m), so
    something in front hides part of it and its visible side, hence its center, is not its own."""
    n = r.shape[0]
    inc = float(np.diff(b).min()) if n > 1 else 0.0  # the beam spacing
    nxt = np.roll(np.arange(n), -1)
    db = np.mod(b[nxt] - b, 2.0 * np.pi)
    edge = (labels[nxt] != labels) & (db <= 1.5 * inc)  # beam i ends a cluster, beam i + 1 starts the next
    occ = np.zeros(nl, dtype=bool)
    i = np.flatnonzero(edge & (r[nxt] < r - margin_m))  # the next cluster is in front of i's
    occ[labels[i]] = True
    j = np.flatnonzero(edge & (r < r[nxt] - margin_m))  # i's cluster is in front of the next
    occ[labels[nxt[j]]] = True
    return occ


def stopped(m: MovingObstacle) -> MovingObstacle:
    """The same track held still where it is now: the hypothesis that it stops or turns back."""
    return MovingObstacle(m.center, m.radius_m, (0.0, 0.0), m.track_id, m.speed_sigma_mps)


def turned_back(m: MovingObstacle) -> MovingObstacle:
    """The same track going back the way it came at its speed: the hypothesis that it turns round
    now (a patrol at its waypoint), which constant velocity never foresees."""
    return MovingObstacle(m.center, m.radius_m, (-m.velocity[0], -m.velocity[1]), m.track_id, m.speed_sigma_mps)


def in_robot_frame(m: MovingObstacle, pose) -> tuple[float, float, float, float]:
    """The track's center and velocity (cx, cy, vx, vy) in the frame of the pose (x, y, θ), where the
    rollouts are."""
    x0, y0, th = pose
    c, s = math.cos(th), math.sin(th)
    ex, ey = m.center[0] - x0, m.center[1] - y0
    return (c * ex + s * ey, -s * ex + c * ey,
            c * m.velocity[0] + s * m.velocity[1], -s * m.velocity[0] + c * m.velocity[1])


def predicted_clearance(query: np.ndarray, tau_s: np.ndarray, moving: list[MovingObstacle],
                        pose, reach_m: float = math.inf, growth_mps: float = 0.0) -> np.ndarray:
    """Surface distance (N, T + 1) from robot-frame rollout points query (N, T + 1, 2) to the moving
    obstacles predicted at each rollout time tau_s (T + 1,) at constant velocity: center + v·τ,
    each disc's radius growing by growth_mps·τ (the velocity is an estimate).
    +inf without moving obstacles, and for a track that never comes within reach_m of the query's
    box (it cannot matter). Candidates x steps at once, one track at a time (a trailing tracks axis
    broadcasts several times slower)."""
    out = np.full(query.shape[:-1], np.inf)
    if not moving:
        return out
    qx, qy = query[..., 0], query[..., 1]
    # each candidate's box, so that a track is only measured against the candidates it can reach
    lo_x, hi_x = qx.min(axis=1) - reach_m, qx.max(axis=1) + reach_m
    lo_y, hi_y = qy.min(axis=1) - reach_m, qy.max(axis=1) + reach_m
    t_end = float(tau_s[-1])
    grow = growth_mps * tau_s
    for m in moving:
        cx, cy, vx, vy = in_robot_frame(m, pose)
        r = m.radius_m + growth_mps * t_end
        near = ((lo_x <= max(cx, cx + vx * t_end) + r) & (hi_x >= min(cx, cx + vx * t_end) - r)
                & (lo_y <= max(cy, cy + vy * t_end) + r) & (hi_y >= min(cy, cy + vy * t_end) - r))
        rows = np.flatnonzero(near)
        if rows.size == 0:
            continue
        whole = rows.size == near.size
        dx = (qx if whole else qx[rows]) - (cx + vx * tau_s)
        dy = (qy if whole else qy[rows]) - (cy + vy * tau_s)
        dx *= dx
        dy *= dy
        dx += dy
        np.sqrt(dx, out=dx)
        dx -= m.radius_m + grow
        if whole:
            np.minimum(out, dx, out=out)
        else:
            out[rows] = np.minimum(out[rows], dx)
    return out

