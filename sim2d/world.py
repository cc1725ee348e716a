"""The simulated world: a pymunk space for contacts, exact kinematics for every motion.

    sim = Sim(load_scenario("paper-s2"), seed=1)
    sim.set_command(0.5, 0.1)      # cmd_vel, at sim time sim.t
    sim.advance(0.1)               # ten physics steps of STEP_S = 0.01 s
    ranges = sim.scan()            # LaserScan ranges (see wolfnav.sim2d.lidar for the conventions)

Time is explicit: `sim.t` is steps · STEP_S, advanced only by `step`/`advance`; nothing here
reads the wall clock, and the only randomness (lidar noise) comes from a Generator seeded with
`seed`. Two runs with the same scenario, seed and command sequence give bit-identical poses.

How motion and physics split: pymunk does not integrate anything. Each step the base turns the
command into (v, ω) (wolfnav.sim2d.base), the pose advances by the exact unicycle arc (formula 21 with
vy = 0, wolfnav.world.motion.unicycle_step), moving obstacles are placed where docs/interfaces.md §5 puts them at
the new t (wolfnav.world.motion.obstacle_position), and the robot and the obstacles are kinematic bodies
set to those poses. pymunk's step then only finds contacts: a contact that begins between the robot
and an obstacle or a wall is a collision (counted, with its time and what was hit). Robots pass
through what they hit, as the log of a real crash would not; the run's verdict is the count.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pymunk

from wolfnav.sim2d.base import DiffDriveBase
from wolfnav.world.geometry import bounds_clearance, obstacle_sdf
from wolfnav.sim2d.lidar import LidarModel, Shapes
from wolfnav.world.model import Obstacle, Scenario
from wolfnav.world.motion import obstacle_position, unicycle_step

STEP_S = 0.01  # physics step [s]: fixed, so that runs are reproducible at any --rate

_ROBOT, _OTHER = 1, 2  # pymunk collision types
_ROBOT_FILTER = pymunk.ShapeFilter(categories=0b01, mask=0b10)
_OTHER_FILTER = pymunk.ShapeFilter(categories=0b10, mask=0b01)  # obstacles never test each other


class Collision(NamedTuple):
    t: float  # sim time the contact began [s]
    other: int | str  # the obstacle's index in the scenario file, or "wall"


class ObstacleState(NamedTuple):
    index: int  # position in the scenario file (the marker id)
    kind: str  # "circle" | "box"
    x: float
    y: float
    angle: float  # [rad]; 0 for circles
    dims: tuple[float, ...]  # circle: (radius,); box: (width, height) [m]


class World:
    """pymunk space with the bound walls, the obstacles and the robot disc; contact detection only."""

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.space = pymunk.Space()
        self.collisions: list[Collision] = []
        self._label: dict[pymunk.Shape, int | str] = {}
        self._moving: list[tuple[Obstacle, pymunk.Body]] = []
        self._t = 0.0
        self._add_walls(scenario.bounds)
        for ob in scenario.obstacles:
            self._add_obstacle(ob)
        self.robot_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        robot_shape = pymunk.Circle(self.robot_body, scenario.robot.radius_m)
        robot_shape.collision_type = _ROBOT
        robot_shape.filter = _ROBOT_FILTER
        self.space.add(self.robot_body, robot_shape)
        self.space.on_collision(_ROBOT, _OTHER, begin=self._begin)

    def _add_walls(self, bounds) -> None:
        xmin, ymin, xmax, ymax = bounds
        corners = [(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)]
        for a, b in zip(corners, corners[1:] + corners[:1]):
            self._add_shape(pymunk.Segment(self.space.static_body, a, b, 0.0), "wall")

    def _add_obstacle(self, ob: Obstacle) -> None:
        if ob.moving:
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            body.position = obstacle_position(ob, 0.0)
            body.angle = ob.angle_rad
            self.space.add(body)
            self._moving.append((ob, body))
            offset, angle = (0.0, 0.0), 0.0
        else:
            body = self.space.static_body
            offset, angle = ob.center, ob.angle_rad
        if ob.kind == "circle":
            shape = pymunk.Circle(body, ob.radius_m, offset)
        else:
            w, h = 0.5 * ob.size[0], 0.5 * ob.size[1]
            c, s = math.cos(angle), math.sin(angle)
            verts = [(offset[0] + c * px - s * py, offset[1] + s * px + c * py)
                     for px, py in ((-w, -h), (w, -h), (w, h), (-w, h))]
            shape = pymunk.Poly(body, verts, radius=0.0)
        self._add_shape(shape, ob.index)

    def _add_shape(self, shape: pymunk.Shape, label: int | str) -> None:
        shape.collision_type = _OTHER
        shape.filter = _OTHER_FILTER
        self._label[shape] = label
        self.space.add(shape)

    def _begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
        arbiter.process_collision = False  # detection only: nothing pushes anything
        self.collisions.append(Collision(self._t, self._label[arbiter.shapes[1]]))

    def update(self, t: float, robot_pose: tuple[float, float, float], dt: float = STEP_S) -> None:
        """Put every body where it is at sim time t and record the contacts that begin there."""
        self._t = t
        for ob, body in self._moving:
            body.position = obstacle_position(ob, t)
        self.robot_body.position = robot_pose[0], robot_pose[1]
        self.robot_body.angle = robot_pose[2]
        self.space.step(dt)


class Sim:
    """The robot base, the world and the lidar over one clock; see the module docstring."""

    def __init__(self, scenario: Scenario, seed: int = 0, step_s: float = STEP_S):
        self.scenario = scenario
        self.step_s = step_s
        self.steps = 0
        self.rng = np.random.default_rng(seed)
        self.base = DiffDriveBase(scenario.robot.limits)
        self.lidar = LidarModel(scenario.lidar)
        r = scenario.robot
        self._pose = (float(r.start[0]), float(r.start[1]), float(r.heading0))
        self.world = World(scenario)
        self._circles = [o for o in scenario.obstacles if o.kind == "circle"]
        self._boxes = [o for o in scenario.obstacles if o.kind == "box"]
        self._radii = np.array([o.radius_m for o in self._circles], dtype=float)
        self._half = np.array([(0.5 * o.size[0], 0.5 * o.size[1]) for o in self._boxes], dtype=float).reshape(-1, 2)
        self._angles = np.array([o.angle_rad for o in self._boxes], dtype=float)
        self.world.update(0.0, self._pose, step_s)

    @property
    def t(self) -> float:
        """Sim time [s]: steps · step_s (a product, not a running sum, so it never drifts)."""
        return self.steps * self.step_s

    @property
    def pose(self) -> tuple[float, float, float]:
        """Ground-truth (x [m], y [m], θ [rad]); θ is not wrapped (it is the integral of ω)."""
        return self._pose

    @property
    def velocity(self) -> tuple[float, float]:
        """The base's actual (v [m/s], ω [rad/s])."""
        return self.base.v, self.base.w

    @property
    def collisions(self) -> list[Collision]:
        return self.world.collisions

    def set_command(self, v: float, w: float) -> bool:
        """A cmd_vel (v [m/s], ω [rad/s]) at the current sim time; False if ignored (not finite)."""
        return self.base.set_command(v, w, self.t)

    def step(self) -> None:
        """One physics step: base dynamics, exact unicycle arc, obstacles moved, contacts found."""
        v, w = self.base.step(self.step_s, self.t)
        self._pose = unicycle_step(*self._pose, v, w, self.step_s)
        self.steps += 1
        self.world.update(self.t, self._pose, self.step_s)

    def advance(self, duration_s: float) -> int:
        """Run round(duration_s / step_s) steps (at least 0); returns how many ran."""
        n = max(0, int(round(duration_s / self.step_s)))
        for _ in range(n):
            self.step()
        return n

    def shapes(self) -> Shapes:
        """Every obstacle at the current t, as arrays for the lidar."""
        t = self.t
        cc = np.array([obstacle_position(o, t) for o in self._circles], dtype=float).reshape(-1, 2)
        bc = np.array([obstacle_position(o, t) for o in self._boxes], dtype=float).reshape(-1, 2)
        return Shapes(cc, self._radii, bc, self._half, self._angles)

    def scan(self) -> np.ndarray:
        """Lidar ranges (float64) from the current pose at the current t; geometry in `self.lidar`."""
        return self.lidar.scan(self._pose, self.shapes(), self.scenario.bounds, self.rng)

    def obstacle_states(self) -> list[ObstacleState]:
        """Ground truth of every obstacle at the current t, in scenario-file order."""
        t = self.t
        out = []
        for o in self.scenario.obstacles:
            x, y = obstacle_position(o, t)
            dims = (o.radius_m,) if o.kind == "circle" else tuple(o.size)
            out.append(ObstacleState(o.index, o.kind, x, y, o.angle_rad if o.kind == "box" else 0.0, dims))
        return out

    def clearance_m(self) -> float:
        """Distance from the robot's edge to the nearest obstacle or wall now (negative: overlap)."""
        p = np.array(self._pose[:2])
        d = float(bounds_clearance(p, self.scenario.bounds))
        t = self.t
        for o in self.scenario.obstacles:
            d = min(d, float(obstacle_sdf(o, p, obstacle_position(o, t))))
        return d - self.scenario.robot.radius_m

    def distance_to_goal_m(self) -> float:
        g = self.scenario.robot.goal
        return math.hypot(self._pose[0] - g[0], self._pose[1] - g[1])

    def reached_goal(self) -> bool:
        """The robot's center is within goal_tolerance of the goal."""
        return self.distance_to_goal_m() <= self.scenario.robot.goal_tolerance_m
