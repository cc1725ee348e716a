"""Scenario files (docs/interfaces.md §5): TOML in, validated `wolfnav.world.model.Scenario` out.

    load_scenario("paper-s2")          # a packaged name: sim2d/scenarios/paper-s2.toml
    load_scenario("my/world.toml")     # or a path
    list_scenarios()                   # [(name, description), ...] of the packaged ones

Everything is checked before anything starts; each problem raises InputError with the file as
`source`, the key's path as `field` (`robot.start`, `obstacle[3].radius`, `lidar.beams`;
obstacle indices count from 0, as marker ids do) and a specific reason.

Keys (SI units, angles in radians):
    name, description                       strings (name defaults to the file's stem)
    [world]  bounds = [xmin, ymin, xmax, ymax]            required; the bounds are walls
    [robot]  radius [m], start = [x, y(, heading)], goal = [x, y]   required
             goal_tolerance [m] (0.25)
             limits over RobotLimits' defaults (paper Table 4): max_speed [m/s], min_speed [m/s]
             (-max_speed..0), max_yaw_rate [rad/s], max_accel [m/s²], max_yaw_accel [rad/s²],
             max_decel [m/s²], max_yaw_decel [rad/s²]
    [lidar]  beams, fov [rad], range_min [m], range_max [m], rate [Hz], noise_std [m] (0 = off)
    [meta]   shortest_path_m [m]: the shortest collision-free path's length, written by
             `wolfnav scenarios generate` for the bench's ratios (checked, not used by the sim)
    [[obstacle]] type = "circle" (radius) | "box" (size = [width, height], angle (0));
             center; velocity = [vx, vy] or waypoints = [[x, y], ...] (≥ 2) with speed [m/s] > 0;
             with waypoints, center may be left out (it is the first waypoint)
"""
from __future__ import annotations

import importlib.util
import math
from dataclasses import replace
import tomllib
from pathlib import Path

import numpy as np

from wolfnav.errors import InputError
from wolfnav.world.geometry import bounds_clearance, obstacle_sdf
from wolfnav.world.model import Obstacle, Scenario
from wolfnav.world.motion import obstacle_position
from wolfnav.params import load_section
from wolfnav.world.robot import Lidar, Robot, RobotDescription, RobotLimits


def _packaged_dir() -> Path:
    """sim2d/scenarios (the layout keeps the files there; a wheel puts them in wolfnav/sim2d/scenarios).

    find_spec reads where the wolfnav.sim2d package lies without running it, so robot code that
    loads a scenario does not import the simulator (importlib.resources.files would import it).
    """
    spec = importlib.util.find_spec("wolfnav.sim2d")
    return Path(next(iter(spec.submodule_search_locations))).resolve() / "scenarios"


SCENARIO_DIR = _packaged_dir()
DEFAULT_SCENARIO = "paper-s2"

# TOML key -> RobotLimits field
_LIMIT_KEYS = {
    "max_speed": "max_speed_mps",
    "min_speed": "min_speed_mps",
    "max_yaw_rate": "max_yaw_rate_rps",
    "max_accel": "max_accel_mps2",
    "max_yaw_accel": "max_yaw_accel_rps2",
    "max_decel": "max_decel_mps2",
    "max_yaw_decel": "max_yaw_decel_rps2",
}
# TOML key -> Lidar field
_LIDAR_KEYS = {
    "beams": "beams",
    "fov": "fov_rad",
    "range_min": "range_min_m",
    "range_max": "range_max_m",
    "rate": "rate_hz",
    "noise_std": "noise_std_m",
}
_TOP_KEYS = {"name", "description", "world", "robot", "lidar", "obstacle", "meta"}
_ROBOT_KEYS = {"radius", "start", "goal", "goal_tolerance", *_LIMIT_KEYS}
_OBSTACLE_KEYS = {"type", "center", "radius", "size", "angle", "velocity", "waypoints", "speed"}


def scenario_path(name: str) -> Path:
    """The file of a packaged scenario (it may not exist: load_scenario reports that)."""
    return SCENARIO_DIR / f"{name}.toml"


def list_scenarios() -> list[tuple[str, str]]:
    """(name, description) of every packaged scenario, sorted by name."""
    out = []
    for path in sorted(SCENARIO_DIR.glob("*.toml")):
        with path.open("rb") as f:
            doc = tomllib.load(f)
        out.append((str(doc.get("name", path.stem)), str(doc.get("description", ""))))
    return out


def resolve(name_or_path: str | Path) -> Path:
    """A packaged scenario's file for a bare name, else the path as given."""
    s = str(name_or_path)
    if "/" not in s and "\\" not in s and not s.endswith(".toml"):
        return scenario_path(s)
    return Path(s)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Read and validate a scenario; raises InputError naming the file, field and reason."""
    path = resolve(name_or_path)
    src = str(path)
    try:
        with path.open("rb") as f:
            doc = tomllib.load(f)
    except FileNotFoundError:
        known = ", ".join(n for n, _ in list_scenarios())
        raise InputError(f"no such file or packaged scenario (packaged: {known})", source=str(name_or_path)) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", source=src) from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML: {exc}", source=src) from None
    except UnicodeDecodeError as exc:  # tomllib decodes the bytes itself: a binary file ends here
        raise InputError(f"not a TOML text file (no UTF-8 at byte {exc.start})", source=src) from None
    return parse_scenario(doc, source=src, default_name=path.stem)


def robot_description(params_file: str | None = None, scenario: Scenario | None = None) -> RobotDescription:
    """The robot a service drives: the defaults, or the scenario's [robot] and [lidar], with the
    parameters file's `robot` section over them (docs/interfaces.md §8)."""
    base = RobotDescription.of(scenario.robot, scenario.lidar) if scenario is not None else RobotDescription()
    return load_section(params_file, "robot", base)


def with_robot(scenario: Scenario, robot: RobotDescription) -> Scenario:
    """`scenario` with this robot (its start and goal stay the scenario's)."""
    return replace(scenario, robot=robot.on(scenario.robot), lidar=robot.lidar)


def parse_scenario(doc: dict, source: str = "", default_name: str = "") -> Scenario:
    """Validate an already-parsed TOML document (what load_scenario does after reading)."""
    r = _Reader(source)
    r.keys(doc, _TOP_KEYS, "")
    name = r.string(doc, "name", "", default=default_name)
    description = r.string(doc, "description", "", default="")

    world = r.table(doc, "world", "", required=True)
    r.keys(world, {"bounds"}, "world")
    bounds = r.numbers(world, "bounds", "world", 4, required=True)
    if bounds[2] <= bounds[0] or bounds[3] <= bounds[1]:
        r.fail("world.bounds", "must be [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin")

    robot_t = r.table(doc, "robot", "", required=True)
    r.keys(robot_t, _ROBOT_KEYS, "robot")
    radius = r.number(robot_t, "radius", "robot", required=True, positive=True)
    start = r.numbers(robot_t, "start", "robot", (2, 3), required=True)
    goal = r.numbers(robot_t, "goal", "robot", 2, required=True)
    tol = r.number(robot_t, "goal_tolerance", "robot", default=Robot.goal_tolerance_m, positive=True)
    limits = _limits(r, robot_t)

    lidar = _lidar(r, r.table(doc, "lidar", "", default={}))
    meta = r.table(doc, "meta", "", default={})  # for benches only: the sim ignores it
    r.keys(meta, {"shortest_path_m"}, "meta")
    r.number(meta, "shortest_path_m", "meta", positive=True)

    raw_obs = doc.get("obstacle", [])
    if not isinstance(raw_obs, list) or not all(isinstance(o, dict) for o in raw_obs):
        r.fail("obstacle", "must be an array of tables ([[obstacle]])")
    obstacles = tuple(_obstacle(r, o, i) for i, o in enumerate(raw_obs))

    robot = Robot(radius_m=radius, start=(start[0], start[1]), goal=(goal[0], goal[1]), goal_tolerance_m=tol,
                  start_heading_rad=start[2] if len(start) == 3 else None, limits=limits)
    _check_clear(r, "robot.start", robot.start, radius, bounds, obstacles, with_moving=True)
    _check_clear(r, "robot.goal", robot.goal, radius, bounds, obstacles, with_moving=False)
    return Scenario(name=name, description=description, bounds=tuple(bounds), robot=robot,
                    obstacles=obstacles, lidar=lidar, source=source)


def _limits(r: "_Reader", t: dict) -> RobotLimits:
    defaults = RobotLimits()
    vals = {}
    for key, attr in _LIMIT_KEYS.items():
        if key == "min_speed":
            vals[attr] = r.number(t, key, "robot", default=defaults.min_speed_mps)
        else:
            vals[attr] = r.number(t, key, "robot", default=getattr(defaults, attr), positive=True)
    if not -vals["max_speed_mps"] <= vals["min_speed_mps"] <= 0.0:
        r.fail("robot.min_speed", "must be between -max_speed and 0 (the base must be able to stop)")
    return RobotLimits(**vals)


def _lidar(r: "_Reader", t: dict) -> Lidar:
    r.keys(t, set(_LIDAR_KEYS), "lidar")
    d = Lidar()
    beams = r.integer(t, "beams", "lidar", default=d.beams)
    fov = r.number(t, "fov", "lidar", default=d.fov_rad, positive=True)
    if fov > 2.0 * math.pi + 1e-12:
        r.fail("lidar.fov", "must be at most 2π (a full turn)")
    rmin = r.number(t, "range_min", "lidar", default=d.range_min_m, nonnegative=True)
    rmax = r.number(t, "range_max", "lidar", default=d.range_max_m, positive=True)
    if rmax <= rmin:
        r.fail("lidar.range_max", f"must be greater than range_min ({rmin})")
    rate = r.number(t, "rate", "lidar", default=d.rate_hz, positive=True)
    noise = r.number(t, "noise_std", "lidar", default=d.noise_std_m, nonnegative=True)
    return Lidar(beams=beams, fov_rad=fov, range_min_m=rmin, range_max_m=rmax, rate_hz=rate, noise_std_m=noise)


def _obstacle(r: "_Reader", t: dict, i: int) -> Obstacle:
    at = f"obstacle[{i}]"
    r.keys(t, _OBSTACLE_KEYS, at)
    kind = r.string(t, "type", at, required=True)
    if kind not in ("circle", "box"):
        r.fail(f"{at}.type", f'must be "circle" or "box", not {kind!r}')
    radius, size, angle = 0.0, (0.0, 0.0), 0.0
    if kind == "circle":
        for key in ("size", "angle"):
            if key in t:
                r.fail(f"{at}.{key}", "only a box has this key (a circle has radius)")
        radius = r.number(t, "radius", at, required=True, positive=True)
    else:
        if "radius" in t:
            r.fail(f"{at}.radius", "only a circle has this key (a box has size and angle)")
        size = tuple(r.numbers(t, "size", at, 2, required=True))
        if min(size) <= 0.0:
            r.fail(f"{at}.size", "width and height must be positive")
        angle = r.number(t, "angle", at, default=0.0)

    velocity = waypoints = None
    speed = 0.0
    if "velocity" in t and "waypoints" in t:
        r.fail(f"{at}.waypoints", "give velocity or waypoints, not both")
    if "velocity" in t:
        velocity = tuple(r.numbers(t, "velocity", at, 2))
    if "speed" in t and "waypoints" not in t:
        r.fail(f"{at}.speed", "speed only applies with waypoints")
    if "waypoints" in t:
        waypoints = _waypoints(r, t, at)
        speed = r.number(t, "speed", at, required=True, positive=True)

    if waypoints is not None and "center" not in t:
        center = waypoints[0]
    else:
        center = tuple(r.numbers(t, "center", at, 2, required=True))
        if waypoints is not None and center != waypoints[0]:
            r.fail(f"{at}.center", f"a patrol starts at its first waypoint {list(waypoints[0])}: leave center out")
    return Obstacle(index=i, kind=kind, center=center, radius_m=radius, size=size, angle_rad=angle,
                    velocity=velocity, waypoints=waypoints, speed_mps=speed)


def _waypoints(r: "_Reader", t: dict, at: str) -> tuple[tuple[float, float], ...]:
    raw = t["waypoints"]
    if not isinstance(raw, list):
        r.fail(f"{at}.waypoints", "must be an array of [x, y] points")
    if len(raw) < 2:
        r.fail(f"{at}.waypoints", f"needs at least 2 points, got {len(raw)}")
    pts = tuple(tuple(r.point(p, f"{at}.waypoints[{k}]", 2)) for k, p in enumerate(raw))
    if all(p == pts[0] for p in pts):
        r.fail(f"{at}.waypoints", "all points are the same: the loop has no length")
    return pts


def _check_clear(r: "_Reader", field: str, p, radius: float, bounds, obstacles, with_moving: bool) -> None:
    """The robot's disc at p must lie inside the bounds and clear of the static obstacles
    (and, for the start, of the moving ones at t = 0)."""
    pt = np.array(p, dtype=float)
    if float(bounds_clearance(pt, bounds)) < radius:
        r.fail(field, f"{list(p)} is outside the bounds {list(bounds)} or within the robot radius ({radius} m) of a wall")
    for o in obstacles:
        if o.moving and not with_moving:
            continue
        d = float(obstacle_sdf(o, pt, obstacle_position(o, 0.0)))
        if d < radius:
            where = "inside" if d < 0 else f"within the robot radius ({radius} m) of"
            moving = " (a moving one, at t = 0)" if o.moving else ""
            r.fail(field, f"{list(p)} is {where} obstacle[{o.index}]{moving}")


class _Reader:
    """Typed access to TOML values that raises InputError with the value's path."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, field: str, reason: str):
        raise InputError(reason, source=self.source, field=field)

    @staticmethod
    def _path(prefix: str, key: str) -> str:
        return f"{prefix}.{key}" if prefix else key

    def keys(self, t: dict, allowed: set[str], prefix: str) -> None:
        for key in t:
            if key not in allowed:
                self.fail(self._path(prefix, key), f"unknown key (expected one of: {', '.join(sorted(allowed))})")

    def _get(self, t: dict, key: str, prefix: str, required: bool, default):
        if key not in t:
            if required:
                self.fail(self._path(prefix, key), "missing (required)")
            return default
        return t[key]

    def table(self, t: dict, key: str, prefix: str, required: bool = False, default=None) -> dict:
        v = self._get(t, key, prefix, required, default)
        if not isinstance(v, dict):
            self.fail(self._path(prefix, key), f"must be a table ([{key}]), not {_tname(v)}")
        return v

    def string(self, t: dict, key: str, prefix: str, required: bool = False, default=None) -> str:
        v = self._get(t, key, prefix, required, default)
        if not isinstance(v, str):
            self.fail(self._path(prefix, key), f"must be a string, not {_tname(v)}")
        return v

    def value(self, v, field: str, positive: bool = False, nonnegative: bool = False) -> float:
        """One finite number (int or float, not bool) at `field`."""
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(field, f"must be a number, not {_tname(v)}")
        v = float(v)
        if not math.isfinite(v):
            self.fail(field, f"must be finite, not {v}")
        if positive and v <= 0.0:
            self.fail(field, f"must be positive, not {v:g}")
        if nonnegative and v < 0.0:
            self.fail(field, f"must not be negative, not {v:g}")
        return v

    def number(self, t: dict, key: str, prefix: str, required: bool = False, default=None,
               positive: bool = False, nonnegative: bool = False) -> float:
        if key not in t and not required:
            return default
        return self.value(self._get(t, key, prefix, required, default), self._path(prefix, key), positive, nonnegative)

    def integer(self, t: dict, key: str, prefix: str, default: int) -> int:
        v = t.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(self._path(prefix, key), f"must be an integer, not {_tname(v)}")
        if v < 1:
            self.fail(self._path(prefix, key), f"must be at least 1, not {v}")
        return v

    def point(self, v, field: str, n) -> list[float]:
        """An array of n numbers (n an int or a tuple of allowed lengths)."""
        lengths = (n,) if isinstance(n, int) else n
        if not isinstance(v, list):
            self.fail(field, f"must be an array of {' or '.join(map(str, lengths))} numbers, not {_tname(v)}")
        if len(v) not in lengths:
            self.fail(field, f"must have {' or '.join(map(str, lengths))} numbers, got {len(v)}")
        return [self.value(x, f"{field}[{k}]") for k, x in enumerate(v)]

    def numbers(self, t: dict, key: str, prefix: str, n, required: bool = False) -> list[float]:
        return self.point(self._get(t, key, prefix, required, None), self._path(prefix, key), n)


def _tname(v) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array",
            dict: "a table"}.get(type(v), type(v).__name__)


__all__ = ["load_scenario", "list_scenarios", "scenario_path", "parse_scenario", "resolve", "DEFAULT_SCENARIO",
           "SCENARIO_DIR"]
