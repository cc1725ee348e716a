"""Dense obstacle areas and the adaptive speed weight ξ of IDWA (Sec. 5.1, formulas 26 to 29).

Readings taken (docs/formulas.md leaves them open):
- (26) is applied to lidar returns: adjacent returns closer than `cluster_join_m` are one obstacle
  (a cluster); the gap between two neighbouring obstacles is D_ab between the facing end returns of
  their clusters. A gap is dense when D_ab <= dense_gap_factor · 2 · R_c, R_c = radius + margin.
- (27) minObs: the least surface distance (range − radius) over the returns of the obstacles that
  border a dense gap, within the sector |bearing| <= dense_sector_rad ahead. No dense gap: +inf.
- (28) Ds = γ · vmax² / (2 · va), the braking-distance reading.
- (29) ξ = ξmin + (ξmax − ξmin) · sin(π/2 · minObs / Ds) for minObs <= Ds, else ξmax.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wolfnav.world.geometry import wrap_angle


@dataclass(frozen=True)
class Returns:
    """The valid lidar returns of one scan, in beam order: range (m) and bearing (rad, robot frame)."""

    ranges: np.ndarray
    bearings: np.ndarray
    circular: bool  # the scan closes on itself (360°), so the last return neighbours the first

    @property
    def points(self) -> np.ndarray:
        return np.column_stack((self.ranges * np.cos(self.bearings), self.ranges * np.sin(self.bearings)))


def returns_from_scan(ranges, angle_min: float, angle_increment: float,
                      range_min: float, range_max: float) -> Returns:
    """Keep finite readings in [range_min, range_max] (REP 117: +inf is "no return")."""
    r = np.asarray(ranges, dtype=float)
    b = angle_min + angle_increment * np.arange(r.shape[0])
    ok = np.isfinite(r) & (r >= range_min) & (r <= range_max)
    circular = abs(angle_increment) * r.shape[0] >= 2.0 * np.pi - 1e-6
    return Returns(r[ok], b[ok], circular)


def gap(a: np.ndarray, b: np.ndarray, theta_a: np.ndarray, theta_b: np.ndarray) -> np.ndarray:
    """(26): D_ab = sqrt(a² + b² − 2ab·cos(θa − θb)), the distance between two returns."""
    return np.sqrt(np.maximum(a * a + b * b - 2.0 * a * b * np.cos(theta_a - theta_b), 0.0))


def clusters(ret: Returns, join_m: float) -> np.ndarray:
    """Cluster label per return: consecutive returns within join_m (by (26)) share a label."""
    n = ret.ranges.shape[0]
    if n == 0:
        return np.zeros(0, dtype=int)
    d = gap(ret.ranges[:-1], ret.ranges[1:], ret.bearings[:-1], ret.bearings[1:])
    labels = np.concatenate(([0], np.cumsum(d > join_m)))
    if ret.circular and labels[-1] > 0 and gap(ret.ranges[-1:], ret.ranges[:1],
                                               ret.bearings[-1:], ret.bearings[:1])[0] <= join_m:
        labels[labels == labels[-1]] = 0  # the cluster across ±π is one obstacle
    return labels


def dense_min_obs(ret: Returns, radius_m: float, inflation_m: float, dense_gap_factor: float,
                  join_m: float, sector_rad: float) -> float:
    """minObs of (27) over the obstacles bordering a dense gap ahead; +inf when there is none."""
    ahead = np.abs(wrap_angle(ret.bearings)) <= sector_rad
    sub = Returns(ret.ranges[ahead], ret.bearings[ahead], ret.circular and bool(np.all(ahead)))
    labels = clusters(sub, join_m)
    if labels.size == 0:
        return float("inf")
    # Facing ends of neighbouring clusters: where the label changes along the beam order.
    change = np.flatnonzero(labels[1:] != labels[:-1])
    left, right = change, change + 1
    if sub.circular and labels[-1] != labels[0]:
        left, right = np.append(left, labels.size - 1), np.append(right, 0)
    if left.size == 0:
        return float("inf")
    d = gap(sub.ranges[left], sub.ranges[right], sub.bearings[left], sub.bearings[right])
    dense = d <= dense_gap_factor * 2.0 * inflation_m
    if not np.any(dense):
        return float("inf")
    dense_labels = np.union1d(labels[left[dense]], labels[right[dense]])
    in_dense = np.isin(labels, dense_labels)
    return float(np.min(sub.ranges[in_dense]) - radius_m)


def safety_distance(gamma: float, v_max_mps: float, accel_mps2: float) -> float:
    """Ds of (28), read as a braking distance: γ · vmax² / (2 · va)."""
    return gamma * v_max_mps ** 2 / (2.0 * accel_mps2)


def adaptive_weight(min_obs_m: float, ds_m: float, xi_min: float, xi_max: float) -> float:
    """ξ of (29) with the π/2 that makes it continuous at minObs = Ds."""
    if not min_obs_m <= ds_m or ds_m <= 0:
        return xi_max
    return xi_min + (xi_max - xi_min) * float(np.sin(0.5 * np.pi * max(min_obs_m, 0.0) / ds_m))
