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

Scale (issue 18 item 10: 100,000 obstacles ran at 0.4 % of real time): positions, clearance and
ground truth come from wolfnav.sim2d.obstacle_arrays (whole-array numpy, bit-identical to the
per-obstacle functions); the lidar only casts against the shapes that can lie within its range;
and a moving body is in the pymunk space only while it is within CONTACT_REACH_M of the robot
(plus its own size), put where it is at every step then: contacts cannot begin anywhere else, and
pymunk's step then costs nothing for the thousands of movers far away.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pymunk

from wolfnav.sim2d.base import DiffDriveBase
from wolfnav.world.geometry import bounds_clearance
from wolfnav.sim2d.lidar import LidarModel, Shapes
from wolfnav.world.model import Obstacle, Scenario
from wolfnav.world.motion import obstacle_position, unicycle_step
from wolfnav.sim2d.obstacle_arrays import ObstacleArrays

STEP_S = 0.01  # physics step [s]: fixed, so that runs are reproducible at any --rate
# Beyond the robot's radius, how far a moving body must be kept where it is [m]: far more than
# robot and obstacles move in a step (< 0.05 m), and pymunk's collision slop (0.1).
CONTACT_REACH_M = 1.0
# Beyond the lidar's range_max, how far a shape still counts for a scan [m]: noise (std 0.01 m
# by default) is added before the range limit, so a return just past the range could come in.
LIDAR_MARGIN_M = 1.0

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

    def __init__(self, scenario: Scenario, arrays: ObstacleArrays | None = None):
        self.scenario = scenario
        self.arrays = arrays if arrays is not None else ObstacleArrays(scenario.obstacles)
        self.space = pymunk.Space()
        self.collisions: list[Collision] = []
        self._label: dict[pymunk.Shape, int | str] = {}
        self._moving: list[tuple[Obstacle, pymunk.Body]] = []
        self._moving_shapes: list[pymunk.Shape] = []
        self._t = 0.0
        self._add_walls(scenario.bounds)
        for ob in scenario.obstacles:
            self._add_obstacle(ob)
        # rows of the moving obstacles in `arrays`, and which of them are in the space now
        self._moving_rows = np.flatnonzero(self.arrays.moving)
        self._in_space = np.zeros(len(self._moving), dtype=bool)
        self._reach_m = scenario.robot.radius_m + CONTACT_REACH_M + self.arrays.reach[self._moving_rows]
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
            self._moving.append((ob, body))  # into the space when it comes near the robot (update)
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
        if ob.moving:
            self._label_shape(shape, ob.index)
            self._moving_shapes.append(shape)
        else:
            self._add_shape(shape, ob.index)

    def _label_shape(self, shape: pymunk.Shape, label: int | str) -> None:
        shape.collision_type = _OTHER
        shape.filter = _OTHER_FILTER
        self._label[shape] = label

    def _add_shape(self, shape: pymunk.Shape, label: int | str) -> None:
        self._label_shape(shape, label)
        self.space.add(shape)

    def _begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
        arbiter.process_collision = False  # detection only: nothing pushes anything
        self.collisions.append(Collision(self._t, self._label[arbiter.shapes[1]]))

    def update(self, t: float, robot_pose: tuple[float, float, float], dt: float = STEP_S,
               xy: np.ndarray | None = None) -> None:
        """Put every body that could touch the robot where it is at sim time t and record the
        contacts that begin there. xy: every obstacle's position at t, when the caller has it."""
        self._t = t
        if self._moving:
            now = (self.arrays.positions(t) if xy is None else xy)[self._moving_rows]
            px, py = robot_pose[0], robot_pose[1]
            close = (now[:, 0] - px) ** 2 + (now[:, 1] - py) ** 2 <= self._reach_m ** 2
            for j in np.flatnonzero(close):
                body = self._moving[j][1]
                body.position = float(now[j, 0]), float(now[j, 1])
                if not self._in_space[j]:
                    self.space.add(body, self._moving_shapes[j])
            for j in np.flatnonzero(self._in_space & ~close):
                self.space.remove(self._moving[j][1], self._moving_shapes[j])
            self._in_space = close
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
        self.obstacles = ObstacleArrays(scenario.obstacles)
        self.world = World(scenario, self.obstacles)
        a = self.obstacles
        self._circles = np.flatnonzero(a.is_circle)  # rows, in scenario-file order
        self._boxes = np.flatnonzero(~a.is_circle)
        self._radii = a.radius[self._circles]
        self._half = 0.5 * a.size[self._boxes]
        self._angles = a.angle[self._boxes]
        self._xy_at: tuple[int, np.ndarray] | None = None
        self.world.update(0.0, self._pose, step_s, self.positions())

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
        self.world.update(self.t, self._pose, self.step_s, self.positions())

    def advance(self, duration_s: float) -> int:
        """Run round(duration_s / step_s) steps (at least 0); returns how many ran."""
        n = max(0, int(round(duration_s / self.step_s)))
        for _ in range(n):
            self.step()
        return n

    def positions(self) -> np.ndarray:
        """(N, 2) every obstacle's center at the current t, scenario-file order (computed once a step)."""
        if self._xy_at is None or self._xy_at[0] != self.steps:
            self._xy_at = (self.steps, self.obstacles.positions(self.t))
        return self._xy_at[1]

    def shapes(self, near=None, radius_m: float = math.inf) -> Shapes:
        """The obstacles at the current t, as arrays for the lidar: all of them, or with `near`
        (x, y) only those some part of which may lie within radius_m of that point."""
        xy = self.positions()
        circles, boxes = self._circles, self._boxes
        keep_c = keep_b = slice(None)
        if near is not None and math.isfinite(radius_m):
            close = self.obstacles.within(xy, near, radius_m)
            keep_c, keep_b = close[circles], close[boxes]
        return Shapes(xy[circles[keep_c]], self._radii[keep_c], xy[boxes[keep_b]], self._half[keep_b],
                      self._angles[keep_b])

    def scan(self) -> np.ndarray:
        """Lidar ranges (float64) from the current pose at the current t; geometry in `self.lidar`.
        Only shapes that can lie within range_max (plus LIDAR_MARGIN_M) are cast against: the
        others could give no return, so the ranges are those of a scan against all of them."""
        near = self.shapes(self._pose[:2], self.lidar.range_max_m + LIDAR_MARGIN_M)
        return self.lidar.scan(self._pose, near, self.scenario.bounds, self.rng)

    def obstacle_states(self) -> list[ObstacleState]:
        """Ground truth of every obstacle at the current t, in scenario-file order."""
        xy = self.positions().tolist()
        return [ObstacleState(o.index, o.kind, x, y, o.angle_rad if o.kind == "box" else 0.0,
                              (o.radius_m,) if o.kind == "circle" else tuple(o.size))
                for o, (x, y) in zip(self.scenario.obstacles, xy)]

    def clearance_m(self) -> float:
        """Distance from the robot's edge to the nearest obstacle or wall now (negative: overlap)."""
        p = np.array(self._pose[:2])
        d = float(bounds_clearance(p, self.scenario.bounds))
        if len(self.obstacles):
            d = min(d, float(self.obstacles.signed_distance(self.positions(), p).min()))
        return d - self.scenario.robot.radius_m

    def distance_to_goal_m(self) -> float:
        g = self.scenario.robot.goal
        return math.hypot(self._pose[0] - g[0], self._pose[1] - g[1])

    def reached_goal(self) -> bool:
        """The robot's center is within goal_tolerance of the goal."""
        return self.distance_to_goal_m() <= self.scenario.robot.goal_tolerance_m
