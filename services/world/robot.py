"""The robot model: what robot code (planner, controller) and the simulator know of the robot.

A disc-shaped differential-drive base: its footprint is `Robot.radius_m`, its speed and
acceleration limits are `RobotLimits`, its 2D lidar is `Lidar`. The lidar is mounted at the
base's centre facing forward (laser frame = base_link): the simulator casts its rays from there
and the controller turns ranges into points from there, so `RobotDescription.lidar_pose` must be 0.
Plain frozen dataclasses, SI units, angles in radians; a scenario file fills them (docs/interfaces.md §5),
and a parameters file's `robot` section lays a `RobotDescription` over them (§8).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from wolfnav.errors import InputError
from wolfnav.params import param


@dataclass(frozen=True)
class RobotLimits:
    """Base limits. Defaults are the paper's Table 4; braking is ours (see sim2d/README)."""

    max_speed_mps: float = param(1.5, "vmax, Table 4")
    min_speed_mps: float = param(0.0, "vmin, Table 4 (negative: it may reverse)")
    max_yaw_rate_rps: float = param(math.radians(30.0), "ωmax, Table 4 (30°/s)")
    max_accel_mps2: float = param(0.2, "va of (21) and (28), Table 4")
    max_yaw_accel_rps2: float = param(math.radians(40.0), "ωa of (21), Table 4 (40°/s²)")
    # Braking is stronger than driving on a real base (motor controllers brake harder than they
    # accelerate); 2x the driving acceleration is a common, conservative choice.
    max_decel_mps2: float = param(0.4, "braking, ours: 2 x max_accel_mps2")
    max_yaw_decel_rps2: float = param(math.radians(80.0), "braking, ours: 2 x max_yaw_accel_rps2")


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
    beams: int = param(360, "rays per scan (the simulator's; a real lidar says so in its LaserScan)", min=1)
    fov_rad: float = param(2.0 * math.pi, "field of view, centred ahead")
    range_min_m: float = param(0.05, "nearer returns are invalid (REP 117)")
    range_max_m: float = param(8.0, "no return beyond: +inf")
    rate_hz: float = param(10.0, "scans per second: the control tick")
    noise_std_m: float = param(0.0, "seeded Gaussian range noise; 0 = off")


@dataclass(frozen=True)
class RobotDescription:
    """What a parameters file's `robot` section describes (docs/interfaces.md §8): the scenario
    file's [robot] and [lidar] without start and goal, so that a real robot needs no scenario."""

    radius_m: float = param(0.2, "the disc footprint, Table 4 (the paper's robot is a point: ours)")
    goal_tolerance_m: float = param(0.25, "within this of the goal it counts as reached")
    limits: RobotLimits = param(RobotLimits(), "speed and acceleration limits, Table 4")
    lidar: Lidar = param(Lidar(), "the 2D lidar; the simulator casts its rays with these")
    lidar_pose: tuple[float, float, float] = param(
        (0.0, 0.0, 0.0), "[m, m, rad] x, y, yaw of the laser frame in base_link; only the centre is supported")

    def __post_init__(self):
        if not 0.0 < self.radius_m < 100.0:
            raise InputError(f"must be a positive length below 100 m, got {self.radius_m:g}", field="radius_m")
        if not self.goal_tolerance_m > 0.0:
            raise InputError(f"must be positive, got {self.goal_tolerance_m:g}", field="goal_tolerance_m")
        if self.lidar_pose != (0.0, 0.0, 0.0):
            # the simulator casts from the base's centre and the controller reads ranges from there
            raise InputError("a lidar off the base's centre is not supported yet: use [0.0, 0.0, 0.0]",
                             field="lidar_pose")
        lim = self.limits
        if not lim.max_speed_mps > 0 or not -lim.max_speed_mps <= lim.min_speed_mps <= 0:
            raise InputError("max_speed_mps must be positive and min_speed_mps in -max_speed_mps..0",
                             field="limits")
        if min(lim.max_yaw_rate_rps, lim.max_accel_mps2, lim.max_yaw_accel_rps2, lim.max_decel_mps2,
               lim.max_yaw_decel_rps2) <= 0:
            raise InputError("yaw rate, accelerations and decelerations must be positive", field="limits")
        lid = self.lidar
        if not (lid.fov_rad > 0 and lid.fov_rad <= 2.0 * math.pi + 1e-12):
            raise InputError("must be in (0, 2π]", field="lidar.fov_rad")
        if not 0.0 <= lid.range_min_m < lid.range_max_m:
            raise InputError("must be 0 <= range_min_m < range_max_m", field="lidar.range_max_m")
        if not lid.rate_hz > 0 or lid.noise_std_m < 0:
            raise InputError("rate_hz must be positive and noise_std_m not negative", field="lidar")

    @staticmethod
    def of(robot: Robot, lidar: Lidar) -> "RobotDescription":
        """The description a scenario's [robot] and [lidar] give."""
        return RobotDescription(robot.radius_m, robot.goal_tolerance_m, robot.limits, lidar)

    def on(self, robot: Robot) -> Robot:
        """`robot` (start and goal) with this description's radius, tolerance and limits."""
        return replace(robot, radius_m=self.radius_m, goal_tolerance_m=self.goal_tolerance_m, limits=self.limits)
