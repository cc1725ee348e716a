"""The robot model: what robot code (planner, controller) and the simulator know of the robot.

A disc-shaped differential-drive base: its footprint is `Robot.radius_m`, its speed and
acceleration limits are `RobotLimits`, its 2D lidar is `Lidar`. The lidar is mounted at the
base's centre facing forward (laser frame = base_link): the simulator casts its rays from there
and the controller turns ranges into points from there, so the mount pose is not a parameter yet.
Plain frozen dataclasses, SI units, angles in radians; a scenario file fills them (docs/interfaces.md §5).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math


@dataclass(frozen=True)
class RobotLimits:
    """Base limits. Defaults are the paper's Table 4; braking is ours (see sim2d/README)."""

    max_speed_mps: float = 1.5
    min_speed_mps: float = 0.0
    max_yaw_rate_rps: float = math.radians(30.0)
    max_accel_mps2: float = 0.2
    max_yaw_accel_rps2: float = math.radians(40.0)
    # Braking is stronger than driving on a real base (motor controllers brake harder than they
    # accelerate); 2x the driving acceleration is a common, conservative choice.
    max_decel_mps2: float = 0.4
    max_yaw_decel_rps2: float = math.radians(80.0)


@dataclass(frozen=True)
class Robot:
    radius_m: float
    start: tuple[float, float]
    goal: tuple[float, float]
    goal_tolerance_m: float = 0.25
    start_heading_rad: float | None = None  # None: faces the goal
    limits: RobotLimits = field(default_factory=RobotLimits)

    @property
    def heading0(self) -> float:
        if self.start_heading_rad is not None:
            return self.start_heading_rad
        return math.atan2(self.goal[1] - self.start[1], self.goal[0] - self.start[0])


@dataclass(frozen=True)
class Lidar:
    beams: int = 360
    fov_rad: float = 2.0 * math.pi
    range_min_m: float = 0.05
    range_max_m: float = 8.0
    rate_hz: float = 10.0
    noise_std_m: float = 0.0  # 0 = off; seeded Gaussian otherwise
