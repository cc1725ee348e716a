"""The scenario model: plain dataclasses, SI units, angles in radians (docs/interfaces.md §5).

`wolfnav.sim2d.scenario` loads and validates TOML into these; everything else (world, map server,
planner, launcher) reads only these types, never the TOML.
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


@dataclass(frozen=True)
class Obstacle:
    """A disc (`radius`) or a box (`size`, `angle`); static, constant velocity, or a patrol loop."""

    index: int  # position in the scenario file; the marker id on sim/obstacles
    kind: str  # "circle" | "box"
    center: tuple[float, float]
    radius_m: float = 0.0
    size: tuple[float, float] = (0.0, 0.0)  # box width, height
    angle_rad: float = 0.0
    velocity: tuple[float, float] | None = None
    waypoints: tuple[tuple[float, float], ...] | None = None
    speed_mps: float = 0.0

    @property
    def moving(self) -> bool:
        return self.velocity is not None or self.waypoints is not None


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    bounds: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax; walls
    robot: Robot
    obstacles: tuple[Obstacle, ...]
    lidar: Lidar = field(default_factory=Lidar)
    source: str = ""  # file it came from, for error messages

    @property
    def static_obstacles(self) -> tuple[Obstacle, ...]:
        return tuple(o for o in self.obstacles if not o.moving)

    @property
    def moving_obstacles(self) -> tuple[Obstacle, ...]:
        return tuple(o for o in self.obstacles if o.moving)
