"""The costmap both planner and controller read: Nav2's inflation layer for a round robot.

Given the clearance d (m) from a point to the nearest obstacle, as Nav2's inflation layer defines it:

- lethal: d < r, r the robot's inscribed radius (a round base: its radius). A disc centred here
  overlaps an obstacle; no path sample may lie here.
- soft: r <= d < R, R = `inflation_radius_m`: cost s(d) = exp(-k (d - r)), k =
  `cost_scaling_factor` [1/m]. Nav2 scales the same curve to 252 (INSCRIBED_INFLATED_OBSTACLE - 1)
  at d = r; here it is 1 at d = r and a path pays `weight` x s(d) per metre on top of its length.
- free: d >= R, cost 0.

Defaults: R = 0.55 m and k = 10 /m are the inflation layer's own defaults; `weight` = 1 (a metre
along a wall at d = r costs as much as a second metre of path) keeps plans ~0.05-0.1 m off where
there is room and still lets them through a door of 2r + 0.1 m. Pure numpy.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NAV2_LETHAL = 254  # Nav2's LETHAL_OBSTACLE
NAV2_INSCRIBED = 253  # Nav2's INSCRIBED_INFLATED_OBSTACLE


@dataclass(frozen=True)
class Inflation:
    inscribed_radius_m: float = 0.2  # r: the lethal zone ends here
    inflation_radius_m: float = 0.55  # R: the soft zone ends here (Nav2 default)
    cost_scaling_factor: float = 10.0  # k [1/m] (Nav2 default)
    weight: float = 1.0  # path cost per metre at soft cost 1

    def __post_init__(self):
        if not self.inscribed_radius_m > 0:
            raise ValueError(f"inscribed_radius_m must be > 0, got {self.inscribed_radius_m}")
        if not self.cost_scaling_factor >= 0 or not self.weight >= 0:
            raise ValueError("cost_scaling_factor and weight must be >= 0")

    def lethal(self, clearance_m) -> np.ndarray:
        """True where a disc of the inscribed radius overlaps an obstacle."""
        return np.asarray(clearance_m) < self.inscribed_radius_m

    def soft_cost(self, clearance_m) -> np.ndarray:
        """s(d) in [0, 1]: exp(-k (d - r)) for r <= d < R, 1 in the lethal zone, 0 beyond R."""
        d = np.asarray(clearance_m, dtype=float)
        s = np.exp(-self.cost_scaling_factor * np.maximum(d - self.inscribed_radius_m, 0.0))
        return np.where(d >= self.inflation_radius_m, 0.0, s)

    def path_cost_per_m(self, clearance_m) -> np.ndarray:
        """What a metre of path pays on top of its length: weight x s(d)."""
        return self.weight * self.soft_cost(clearance_m)

    def nav2_cost(self, clearance_m) -> np.ndarray:
        """The same zones in Nav2's 0-254 scale (for display and comparison): 254 inside an obstacle,
        253 in the lethal zone, round(252 s(d)) in the soft zone, 0 free."""
        d = np.asarray(clearance_m, dtype=float)
        out = np.rint(252.0 * self.soft_cost(d)).astype(np.uint8)
        out[self.lethal(d)] = NAV2_INSCRIBED
        out[d <= 0.0] = NAV2_LETHAL
        return out


def for_robot(radius_m: float, **overrides) -> Inflation:
    """The inflation for a round robot of radius radius_m (its inscribed radius); R is at least
    r + 0.1 m so a large robot still gets a soft band."""
    base = Inflation()
    kw = dict(inscribed_radius_m=float(radius_m),
              inflation_radius_m=max(base.inflation_radius_m, float(radius_m) + 0.1))
    kw.update(overrides)
    return Inflation(**kw)
