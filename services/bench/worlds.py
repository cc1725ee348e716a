"""Generated worlds for `wolfnav bench nav`: seeded families of scenario files, each checked to have a path.

    text = generate("clutter", seed=3, difficulty=0.5)   # the TOML text, the same bytes for the same arguments
    write_worlds("doorways", seed=0, count=10, out="logs/worlds")

Kinds (difficulty d in [0, 1], default 0.5):
- clutter: a BARN-like field of 0.075 m discs on a 0.15 m grid between start and goal, grown by a
  cellular automaton from a random fill (fill 0.3 + 0.15 d; more fill, bigger blobs), with a passage
  carved along a random walk from start to goal, narrower as d grows (down to 2r + 0.2 m).
- doorways: an office of 2 x 2 to 3 x 3 rooms behind 0.1 m walls, one door per wall between
  neighbouring rooms, doors from 2 m wide (d = 0) down to 2r + 0.2 m (d = 1), furniture boxes
  (0 to 3 per room with d); start and goal in opposite corner rooms.
- large: a 30 m to 60 m square map with 50 + 250 d obstacles (discs of 0.2 to 1.5 m, boxes up to
  3 m at any angle), start and goal near opposite corners.
- crowd: one of the three above (chosen by the seed) plus 2 + 10 d movers (discs and boxes,
  0.2 to 0.8 m/s): some cross the straight line start -> goal at constant velocity, some come
  head-on along it, the rest patrol loops.

Every world is parsed by the scenario loader and has an exactly checked path for the robot
(wolfnav.bench.pathcheck) before it is returned; its length is written as `[meta] shortest_path_m`.
A candidate without a path is drawn again from the same generator, so the output stays a function
of (kind, seed, difficulty). Numbers are written with fixed decimals, so the bytes are too.
"""
from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np

from wolfnav.bench.pathcheck import shortest_length
from wolfnav.errors import InputError

KINDS = ("clutter", "doorways", "large", "crowd")
ROBOT_RADIUS_M = 0.2
GOAL_TOLERANCE_M = 0.3
MIN_DOOR_M = 2 * ROBOT_RADIUS_M + 0.2  # the narrowest door: 2r + 0.2 m
MAX_ATTEMPTS = 50
KIND_HELP = {
    "clutter": "BARN-like field of small discs grown by cellular automata, with a carved passage "
               "(d: fill 0.3..0.45 and passage width 2r+0.6 .. 2r+0.2 m)",
    "doorways": "office of 2x2..3x3 rooms, one door per wall (d: door width 2 m .. 2r+0.2 m, furniture 0..3 per room)",
    "large": "30..60 m square maps (d: 50..300 obstacles)",
    "crowd": "clutter, doorways or large plus movers (d: 2..12 movers; 0.2..0.8 m/s; crossing, head-on, patrols)",
}


class World:
    """A scenario being built: bounds, robot, obstacles as TOML-ready dicts."""

    def __init__(self, bounds, start, goal):
        self.bounds = [float(v) for v in bounds]
        self.start, self.goal = [float(v) for v in start], [float(v) for v in goal]
        self.obstacles: list[dict] = []

    def circle(self, x, y, r, **motion):
        self.obstacles.append({"type": "circle", "center": [x, y], "radius": r, **motion})

    def box(self, x, y, w, h, angle=0.0, **motion):
        self.obstacles.append({"type": "box", "center": [x, y], "size": [w, h], "angle": angle, **motion})


def _num(v) -> str:
    return f"{float(v):.4f}"


def _arr(v) -> str:
    if v and isinstance(v[0], (list, tuple)):
        return "[" + ", ".join(_arr(p) for p in v) + "]"
    return "[" + ", ".join(_num(x) for x in v) + "]"


def to_toml(name: str, description: str, w: World, shortest_m: float | None) -> str:
    lines = [f'name = "{name}"', f'description = "{description}"', "", "[world]", f"bounds = {_arr(w.bounds)}", "",
             "[robot]", f"radius = {_num(ROBOT_RADIUS_M)}", f"start = {_arr(w.start)}", f"goal = {_arr(w.goal)}",
             f"goal_tolerance = {_num(GOAL_TOLERANCE_M)}"]
    if shortest_m is not None:
        lines += ["", "[meta]", f"shortest_path_m = {_num(shortest_m)}"]
    for ob in w.obstacles:
        lines += ["", "[[obstacle]]", f'type = "{ob["type"]}"']
        for key in ("center", "radius", "size", "angle", "velocity", "waypoints", "speed"):
            if key in ob and not (key == "center" and "waypoints" in ob):
                v = ob[key]
                lines.append(f"{key} = {_arr(v) if isinstance(v, (list, tuple)) else _num(v)}")
    return "\n".join(lines) + "\n"


# ---- the kinds -------------------------------------------------------------------------------------

def clutter(rng: np.random.Generator, d: float) -> World:
    """BARN-like: cells of 0.15 m over a 4.5 m x 4.5 m field, a random fill smoothed by a cellular
    automaton (a cell fills with >= 5 filled of its 9, stays with >= 4), then a carved passage."""
    cell, n = 0.15, 30
    x0, y0 = 0.25, 3.0
    w = World([0.0, 0.0, 5.0, 10.5], [2.5, 1.0], [2.5, 9.5])
    grid = rng.random((n, n)) < 0.3 + 0.15 * d
    for _ in range(2):
        p = np.pad(grid, 1)
        around = sum(p[1 + dj:n + 1 + dj, 1 + di:n + 1 + di] for dj in (-1, 0, 1) for di in (-1, 0, 1))
        grid = np.where(grid, around >= 4, around >= 5)
    # The passage: a random walk in x as y climbs the field; discs closer than `half` to it go.
    half = ROBOT_RADIUS_M + 0.075 + 0.1 + 0.2 * (1.0 - d)
    ys = y0 + (np.arange(n) + 0.5) * cell
    xs = x0 + (np.arange(n) + 0.5) * cell
    walk = np.clip(2.5 + np.cumsum(rng.normal(0.0, 0.12, n + 2)), 0.6, 4.4)
    centre = np.interp(ys, np.linspace(y0 - cell, y0 + (n + 1) * cell, n + 2), walk)
    walk_pts = np.stack([centre, ys], axis=1)
    for j in range(n):
        for i in range(n):
            if grid[j, i]:
                gap = np.min(np.hypot(walk_pts[:, 0] - xs[i], walk_pts[:, 1] - ys[j]))
                if gap >= half:
                    w.circle(xs[i], ys[j], 0.075)
    return w


def doorways(rng: np.random.Generator, d: float) -> World:
    nx, ny = int(rng.integers(2, 4)), int(rng.integers(2, 4))
    rw, rh = float(rng.uniform(3.0, 4.0)), float(rng.uniform(3.0, 4.0))
    W, H, t = nx * rw, ny * rh, 0.1
    w = World([0.0, 0.0, W, H], [0.5 * rw, 0.5 * rh], [W - 0.5 * rw, H - 0.5 * rh])

    def door_width() -> float:
        return MIN_DOOR_M + (2.0 - MIN_DOOR_M) * (1.0 - d) * float(rng.uniform(0.5, 1.0))

    def wall_with_door(fixed: float, lo: float, hi: float, vertical: bool) -> None:
        dw = door_width()
        a = float(rng.uniform(lo + 0.3, hi - 0.3 - dw))
        for s0, s1 in ((lo, a), (a + dw, hi)):
            if s1 - s0 > 1e-6:
                mid, length = 0.5 * (s0 + s1), s1 - s0
                if vertical:
                    w.box(fixed, mid, t, length)
                else:
                    w.box(mid, fixed, length, t)

    for k in range(1, nx):
        for j in range(ny):
            wall_with_door(k * rw, j * rh, (j + 1) * rh, vertical=True)
    for k in range(1, ny):
        for i in range(nx):
            wall_with_door(k * rh, i * rw, (i + 1) * rw, vertical=False)
    for i in range(nx):
        for j in range(ny):
            for _ in range(int(rng.integers(0, 1 + round(3 * d)))):
                bw, bh = float(rng.uniform(0.4, 1.2)), float(rng.uniform(0.4, 1.0))
                cx = float(rng.uniform(i * rw + 0.3 + bw / 2, (i + 1) * rw - 0.3 - bw / 2))
                cy = float(rng.uniform(j * rh + 0.3 + bh / 2, (j + 1) * rh - 0.3 - bh / 2))
                if min(math.dist((cx, cy), w.start), math.dist((cx, cy), w.goal)) > 1.2:
                    w.box(cx, cy, bw, bh)
    return w


def large(rng: np.random.Generator, d: float, size: float | None = None, count: int | None = None) -> World:
    """size, count: the map's side and obstacle count instead of the drawn ones (the draws are made
    anyway, so the rest of the world follows the same generator state; `wolfnav bench perf --only
    plan` times 60 m maps, `wolfnav bench scaling` varies both)."""
    drawn = float(rng.uniform(30.0, 60.0))
    size = drawn if size is None else float(size)
    drawn_count = int(round((50 + 250 * d) * rng.uniform(0.9, 1.1)))
    count = min(max(drawn_count, 50), 300) if count is None else int(count)
    w = World([0.0, 0.0, size, size], [2.0, 2.0], [size - 2.0, size - 2.0])
    while len(w.obstacles) < count:
        x, y = rng.uniform(0.5, size - 0.5, 2)
        if rng.random() < 0.5:
            r = float(rng.uniform(0.2, 1.5))
            if min(math.dist((x, y), w.start), math.dist((x, y), w.goal)) > r + 1.0:
                w.circle(float(x), float(y), r)
        else:
            bw, bh = rng.uniform(0.3, 3.0, 2)
            if min(math.dist((x, y), w.start), math.dist((x, y), w.goal)) > 0.5 * math.hypot(bw, bh) + 1.0:
                w.box(float(x), float(y), float(bw), float(bh), float(rng.uniform(-math.pi, math.pi)))
    return w


def crowd(rng: np.random.Generator, d: float) -> World:
    base = ("clutter", "doorways", "large")[int(rng.integers(0, 3))]
    w = BUILDERS[base](rng, d)
    s, g = np.array(w.start), np.array(w.goal)
    line = g - s
    length = float(np.hypot(*line))
    along, across = line / length, np.array([-line[1], line[0]]) / length
    xmin, ymin, xmax, ymax = w.bounds
    movers = int(round(2 + 10 * d))
    for k in range(movers):
        speed = float(rng.uniform(0.2, 0.8))
        shape = {"radius": float(rng.uniform(0.15, 0.35))} if rng.random() < 0.6 else \
            {"size": [float(rng.uniform(0.3, 0.6)), float(rng.uniform(0.3, 0.6))]}
        role = k % 3  # 0: crossing, 1: head-on, 2: patrol
        if role == 0:  # crosses the line at a point the robot reaches at about the same time
            f = float(rng.uniform(0.25, 0.8))
            side = 1.0 if rng.random() < 0.5 else -1.0
            # the robot at ~0.5 m/s reaches f * length after 2 f length s; the mover covers as much sideways
            off = min(speed * 2.0 * f * length, 0.5 * (xmax - xmin))
            c = s + f * length * along + side * off * across
            motion = {"center": _inside(c, w.bounds), "velocity": list(-side * speed * across)}
        elif role == 1:  # starts beyond the middle of the line, comes straight at the robot
            c = s + float(rng.uniform(0.55, 0.9)) * length * along
            motion = {"center": _inside(c, w.bounds), "velocity": list(-speed * along)}
        else:  # a loop through two or three points near the line
            pts = [_inside(s + float(rng.uniform(0.2, 0.9)) * length * along
                           + float(rng.uniform(-3.0, 3.0)) * across, w.bounds) for _ in range(int(rng.integers(2, 4)))]
            motion = {"waypoints": pts, "speed": speed}
        start_of = motion.get("center") or motion["waypoints"][0]
        if math.dist(start_of, w.start) < 2.0:
            continue  # the loader wants the start clear at t = 0; 2 m leaves the robot room to react
        kind = {"type": "circle"} if "radius" in shape else {"type": "box", "angle": 0.0}
        w.obstacles.append({**kind, **shape, **motion})
    return w


def _inside(p, bounds, margin: float = 0.5) -> list[float]:
    return [float(np.clip(p[0], bounds[0] + margin, bounds[2] - margin)),
            float(np.clip(p[1], bounds[1] + margin, bounds[3] - margin))]


BUILDERS = {"clutter": clutter, "doorways": doorways, "large": large, "crowd": crowd}


# ---- checked output ----------------------------------------------------------------------------------

def world_name(kind: str, seed: int) -> str:
    return f"{kind}-{seed:04d}"


def generate(kind: str, seed: int, difficulty: float = 0.5) -> str:
    """One checked world's TOML text (see the module docstring)."""
    return generate_checked(kind, seed, difficulty)[0]


def generate_checked(kind: str, seed: int, difficulty: float = 0.5) -> tuple[str, np.ndarray]:
    """The TOML text and the checked path (points start -> goal) whose length it records."""
    from wolfnav.world.scenario import parse_scenario

    if kind not in BUILDERS:
        raise InputError(f"unknown kind {kind!r}; choose from {', '.join(KINDS)}", field="KIND")
    if not 0.0 <= difficulty <= 1.0:
        raise InputError(f"must be in [0, 1], got {difficulty:g}", field="--difficulty")
    if seed < 0:
        raise InputError(f"must not be negative, got {seed}", field="--seed")
    rng = np.random.default_rng([KINDS.index(kind), seed])
    name = world_name(kind, seed)
    for attempt in range(MAX_ATTEMPTS):
        w = BUILDERS[kind](rng, difficulty)
        desc = f"generated {kind}, seed {seed}, difficulty {difficulty:g}: {len(w.obstacles)} obstacles" + \
            (f" ({sum(1 for o in w.obstacles if 'velocity' in o or 'waypoints' in o)} moving)" if kind == "crowd" else "")
        try:
            scenario = parse_scenario(tomllib.loads(to_toml(name, desc, w, None)), source=name)
        except InputError:
            continue  # start or goal not clear: draw again
        length, points = shortest_length(scenario)
        if not math.isfinite(length):
            continue
        text = to_toml(name, desc, w, length)
        parse_scenario(tomllib.loads(text), source=name)  # the file as written loads too
        return text, points
    raise RuntimeError(f"{kind} seed {seed}: no world with a path in {MAX_ATTEMPTS} draws")


def write_worlds(kind: str, seed: int, count: int, out: str | Path, difficulty: float = 0.5) -> list[Path]:
    """Worlds seed .. seed + count - 1 as out/<kind>-<seed>.toml (each seed its own world, so a
    world is the same whether made alone or in a batch)."""
    if count < 1:
        raise InputError(f"must be at least 1, got {count}", field="--count")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for s in range(seed, seed + count):
        path = out / f"{world_name(kind, s)}.toml"
        path.write_text(generate(kind, s, difficulty))
        paths.append(path)
    return paths
