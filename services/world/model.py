"""The world model: a scenario's obstacles and bounds as plain dataclasses, SI units, angles in
radians (docs/interfaces.md §5), with the robot of `wolfnav.world.robot` in it.

`wolfnav.world.scenario` loads and validates TOML into these; everything else (sim, map server,
planner, controller, launcher) reads only these types, never the TOML.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from wolfnav.world.robot import Lidar, Robot, RobotLimits

__all__ = ["Lidar", "Obstacle", "Robot", "RobotLimits", "Scenario"]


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
