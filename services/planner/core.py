"""Global path planning on an occupancy grid with a swarm optimizer (Sec. 7.1), Nav2-style.

    result = create_plan(grid, start, goal, "gsgwo", seed=0)

A path is W intermediate waypoints between start and goal; the optimizer (gsgwo, gwo or pso, see
`PLANNERS`) searches the 2W coordinates inside the map's box for the least `PathCost`, expressed
as offsets from W points on the straight line (`PlannerConfig.relative`; why: README.md). The steps:

1. checks, each with its reason: `no_map`, `start_outside_map`, `goal_outside_map` (off the grid),
   `start_occupied`, `goal_occupied` (closer than r_infl = robot radius + margin to an obstacle),
   `unreachable` (start and goal in
   different connected components of the free inflated space; cheap, so a walled-in goal fails fast);
2. the initial pack (`initial_pack`): bowed lines around the straight line start -> goal;
3. the optimizer; if its best path is infeasible, up to `restarts` more runs with the same generator;
   still infeasible: `no_feasible_path` (the best infeasible path is returned, for inspection);
4. post-processing (`postprocess.shortcut`, then `postprocess.refine` and a second shortcut),
   reported apart in `post_waypoints`.

The pure core: numpy in, dataclasses out; no bus, no files. Only `time_ms` reads the clock.
"""
from __future__ import annotations

import math
import time
from collections import OrderedDict
from dataclasses import dataclass, field, replace

import numpy as np

from wolfnav.costmap import Inflation
from wolfnav.mapgrid import Grid
from wolfnav.params import param
from wolfnav.planner import optimizers
from wolfnav.planner.names import GUIDED, PLANNERS
from wolfnav.planner.guide import astar_cells, turning_points
from wolfnav.planner.pathcost import PathCost, PathCostWeights, _cached, _grid_key, clearance_field, free_labels
from wolfnav.planner.postprocess import refine, shortcut
from wolfnav.world.geometry import polyline_length

REASONS = ("start_outside_map", "goal_outside_map", "start_occupied", "goal_occupied", "no_map", "unreachable",
           "no_feasible_path")


# Fields a parameters file's `planner` section leaves out: the `robot` section fills them.
PARAMS_SKIP = ("robot_radius_m",)


@dataclass(frozen=True)
class PlannerConfig:
    waypoints: int = param(5, "W, intermediate path nodes (Sec. 7.1)", min=1)
    population: int = param(20, "N, the pack (Sec. 7.1)", min=4)
    iterations: int = param(100, "K, iterations (Sec. 7.1)", min=1)
    max_evaluations: int = param(0, "budget per plan in cost evaluations, over the restarts too (0: K and the "
                                    "restarts decide); checked per iteration, so the same seed gives the same plan",
                                 min=0)
    budget_ms: float = param(0.0, "wall-clock cap per plan (0: none): the optimizer stops there with its best so "
                                  "far (guided: at least the guide); never applied in lockstep runs", min=0.0)
    robot_radius_m: float = param(0.2, "the disc footprint (the robot description's radius_m)")
    margin_m: float = param(0.1, "extra clearance on top of the radius: covers the grid's ~res/sqrt(2) error")
    restarts: int = param(2, "extra optimizer runs when the first ends infeasible")
    bow_frac: float = param(0.2, "initial pack: bow amplitude up to this x |goal - start| either side")
    jitter_frac: float = param(0.05, "... plus per-waypoint jitter up to this x |goal - start|")
    postprocess: bool = param(True, "shortcut the raw path into post_waypoints ...")
    refine: bool = param(True, "... then slide its vertices to the inflated obstacles' edges (pattern search)")
    refine_step_m: float = param(0.2, "the pattern search's first step; it halves down to a quarter cell")
    relative: bool = param(True, "decision vector = waypoint offsets from the straight line (see create_plan)")
    frame: str = param("xy", "axes of those offsets: line (along, normal to start -> goal) or xy (the map's)",
                       choices=("line", "xy"))
    restart_iterations: float = param(0.3, "a restart runs this fraction of K (at least 1 iteration) ...")
    restart_seed: float = param(0.5, "... and this fraction of its pack starts around the best path so far")
    lookup: str = param("cell", "path cost clearance: cell (nearest cell) or table (bilinear, half-cell table)",
                        choices=("cell", "table"))
    # the guided planners (GUIDED): wolfnav.costmap's zones instead of the margin, and the guide's pack
    inflation_radius_m: float = param(0.55, "R, end of the soft zone (at least robot radius + 0.1 m)")
    cost_scaling_factor: float = param(20.0, "k [1/m] of the soft cost exp(-k (d - r)); Nav2 default 10: README")
    soft_weight: float = param(0.3, "path cost per metre at soft cost 1 (README: 1 made doorway plans 3 % long)")
    guided_iterations: int = param(30, "K of the guided planners: the pack starts on a feasible guide, and over 50 "
                                       "BARN and 50 doorway worlds K = 30 gave K = 100's lengths at half the time", min=1)
    guide_seed: float = param(0.5, "this fraction of the pack starts on the guide (jittered), the rest uniform")
    fallback: bool = param(True, "gsgwo, gwo, pso: a request they find no room for (no path at r + margin, an "
                                 "endpoint inside the margin) goes to gsgwo-guided, which decides (never gsgwo-paper)")
    # the optimizers' own constants: gsgwo's for gsgwo and gsgwo-guided (gsgwo-paper and gwo are the
    # paper's fixed references, Table 2), pso's for pso
    gsgwo: optimizers.GSGWOConfig = param(optimizers.IMPROVED_GSGWO, "GSGWO (8)-(20), Table 2 but Smax")
    pso: optimizers.PSOConfig = param(optimizers.PSOConfig(), "the PSO baseline")

    @property
    def inflation_m(self) -> float:
        return self.robot_radius_m + self.margin_m

    def optimizer_config(self, planner: str):
        """The optimizer constants `planner` runs with: `gsgwo` or `pso` of this config, or None for
        the fixed references (gsgwo-paper, gwo), which keep their own."""
        return {"gsgwo": self.gsgwo, "pso": self.pso}.get(PLANNERS.get(planner, ""))

    def costmap(self) -> Inflation:
        """The costmap zones of the guided planners (lethal below the robot radius)."""
        return Inflation(self.robot_radius_m, max(self.inflation_radius_m, self.robot_radius_m + 0.1),
                         self.cost_scaling_factor, self.soft_weight)

    def clearance_needed_m(self, planner: str) -> float:
        """Least clearance of a start or path point for `planner`: the robot radius for the guided
        planners (the soft zone is paid, not forbidden), radius + margin for the paper's."""
        return self.robot_radius_m if planner in GUIDED else self.inflation_m


def plan_budget(config: PlannerConfig, t0: float, spent: int = 0) -> optimizers.Budget:
    """The budget left to a plan begun at perf_counter t0 that has spent `spent` evaluations."""
    return optimizers.Budget(config.max_evaluations - spent if config.max_evaluations > 0 else None,
                             t0 + config.budget_ms / 1e3 if config.budget_ms > 0 else None)


@dataclass
class PlanResult:
    planner: str
    seed: int
    feasible: bool
    reason: str  # "" when feasible, else one of REASONS
    waypoints: np.ndarray  # (W+2, 2) the optimizer's path, start -> goal; (0, 2) when none was searched
    length_m: float  # of `waypoints` (nan when none)
    fitness: float  # the optimizer's cost of `waypoints` (= length_m when feasible)
    time_ms: float  # wall time of the whole call, post-processing included
    post_waypoints: np.ndarray  # after shortcutting (== waypoints when off or infeasible)
    post_length_m: float
    evaluations: int = 0
    runs: int = 0  # optimizer runs (1 + restarts used)
    curve: np.ndarray = field(default_factory=lambda: np.empty(0))  # best cost per iteration, last run
    load_ms: float = 0.0  # a kernel load this call paid, not in time_ms (a hand-over's first guided plan)
    handed_over: str = ""  # "<planner>: <reason>" when that planner found no room and FALLBACK_PLANNER answered

    def path(self, raw: bool = False) -> np.ndarray:
        """The path to publish: post-processed by default, the optimizer's own with raw=True."""
        return self.waypoints if raw else self.post_waypoints


def initial_pack(start, goal, n: int, waypoints: int, lower, upper, rng: np.random.Generator,
                 bow_frac: float = 0.4, jitter_frac: float = 0.05) -> np.ndarray:
    """(n, 2W) start vectors: waypoint i at fraction f_i = i/(W+1) along start -> goal, pushed
    sideways by b sin(pi f_i) (b uniform in +-bow_frac D, one bow per wolf, D = |goal - start|) plus
    a per-waypoint jitter uniform in +-jitter_frac D on both axes, clipped to the map.

    Smooth bows on both sides give the pack paths in several homotopy classes from the start,
    instead of uniform points that zigzag across the map.
    """
    s, g = np.asarray(start, float), np.asarray(goal, float)
    d = g - s
    dist = max(float(np.hypot(*d)), 1e-9)
    normal = np.array([-d[1], d[0]]) / dist
    f = np.arange(1, waypoints + 1) / (waypoints + 1)
    bow = rng.uniform(-bow_frac, bow_frac, size=(n, 1)) * dist * np.sin(np.pi * f)[None]
    pts = s + f[None, :, None] * d + bow[..., None] * normal
    pts = pts + rng.uniform(-jitter_frac, jitter_frac, size=pts.shape) * dist
    return np.clip(pts.reshape(n, -1), lower, upper)


def seeded_pack(init: np.ndarray, x_best: np.ndarray, frac: float, lower, upper, rng: np.random.Generator,
                jitter_m: float) -> np.ndarray:
    """A restart's pack: the first round(frac N) rows of `init` replaced by the best decision vector
    so far (row 0 exactly, the others jittered uniformly by +-jitter_m per coordinate). A run that
    ends infeasible has mostly converged onto a path that grazes an obstacle: its neighbourhood
    holds feasible paths of about the same length, which a fresh pack would have to find again."""
    k = min(len(init), max(1, round(frac * len(init))))
    out = init.copy()
    out[:k] = x_best + rng.uniform(-jitter_m, jitter_m, size=(k, init.shape[1]))
    out[0] = x_best
    return np.clip(out, lower, upper)


def reference_points(start, goal, waypoints: int) -> np.ndarray:
    """(2W,) the W points evenly spaced on the straight line start -> goal, flattened."""
    s, g = np.asarray(start, float), np.asarray(goal, float)
    f = np.arange(1, waypoints + 1) / (waypoints + 1)
    return (s + f[:, None] * (g - s)).ravel()


def _search_box(grid: Grid, waypoints: int) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds of the decision vector: the map, less one cell on each side."""
    res = grid.resolution_m
    lo = np.array([grid.origin[0] + res, grid.origin[1] + res])
    hi = np.array([grid.origin[0] + (grid.width - 1) * res, grid.origin[1] + (grid.height - 1) * res])
    return np.tile(lo, waypoints), np.tile(hi, waypoints)


def line_frame(start, goal) -> np.ndarray:
    """(2, 2) rows: the unit vector along start -> goal and its left normal."""
    d = np.asarray(goal, float) - np.asarray(start, float)
    t = d / max(float(np.hypot(*d)), 1e-12)
    return np.array([t, [-t[1], t[0]]])


def _line_box(grid: Grid, start, goal, waypoints: int, base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the (along, normal) offsets: along within +-half the spacing D/(W+1) of the
    reference points (the waypoints keep their order along the line), normal as far as the
    reference point can go across the line and stay in the map box of `_search_box`."""
    lo_xy, hi_xy = (b[:2] for b in _search_box(grid, 1))
    R = line_frame(start, goal)
    h = float(np.hypot(*(np.asarray(goal, float) - np.asarray(start, float)))) / (waypoints + 1)
    lower, upper = [], []
    for p in base.reshape(-1, 2):
        v_lo, v_hi = -np.inf, np.inf
        for ax in (0, 1):
            nx = R[1, ax]
            if abs(nx) > 1e-12:
                a, b = sorted(((lo_xy[ax] - p[ax]) / nx, (hi_xy[ax] - p[ax]) / nx))
                v_lo, v_hi = max(v_lo, a), min(v_hi, b)
        lower += [-0.5 * h, min(v_lo, 0.0)]
        upper += [0.5 * h, max(v_hi, 0.0)]
    return np.array(lower), np.array(upper)


def _fail(planner: str, seed: int, reason: str, t0: float, P=None, fitness=math.nan,
          evaluations: int = 0, runs: int = 0, curve=None) -> PlanResult:
    P = np.empty((0, 2)) if P is None else P
    length = polyline_length(P) if len(P) else math.nan
    return PlanResult(planner, seed, False, reason, P, length, fitness, (time.perf_counter() - t0) * 1e3,
                      P, length, evaluations, runs, np.empty(0) if curve is None else curve)


def check_endpoints(grid: Grid | None, start, goal, inflation_m: float) -> str:
    """'' when a search is worth running, else the reason it is not (no_map, start_occupied, ...)."""
    if grid is None or grid.data.size == 0 or not (grid.resolution_m > 0):
        return "no_map"
    cf = clearance_field(grid)
    for name, p in (("start", start), ("goal", goal)):
        if not cf.contains(p):
            return f"{name}_outside_map"
        if cf.lookup(np.array([p[0]]), np.array([p[1]]))[0] < inflation_m:
            return f"{name}_occupied"
    labels = free_labels(grid, inflation_m)
    (rs, cs), (rg, cg) = grid.world_to_cell(np.array([start, goal], dtype=float))
    if labels[rs, cs] != labels[rg, cg]:
        return "unreachable"
    return ""


def postprocess(P: np.ndarray, cost: PathCost, config: PlannerConfig, resolution_m: float) -> np.ndarray:
    """Shortcutting, then (config.refine) the pattern search and a second shortcut: never longer,
    always feasible (a refined path that somehow is not falls back to the shortcut one)."""
    post = shortcut(P, cost.segment_clear)
    if not config.refine:
        return post
    refined = shortcut(refine(post, cost.cost_of_points, config.refine_step_m, 0.25 * resolution_m),
                       cost.segment_clear)
    if cost.feasible(refined) and polyline_length(refined) <= polyline_length(post):
        return refined
    return post


def create_plan(grid: Grid | None, start, goal, planner: str = "gsgwo", seed: int = 0,
                config: PlannerConfig = PlannerConfig()) -> PlanResult:
    """One global plan from start to goal (world meters) on `grid` by the optimizer `planner`.

    With config.fallback, a plan the paper's way (r + margin as a wall, W fixed) that fails for
    want of room (no_feasible_path, unreachable, an endpoint within the margin) is handed to
    FALLBACK_PLANNER, whose guide decides reachability on the costmap: its plan (planner named
    so in the result) or its verdict is the answer. gsgwo-paper never falls back (Tables 3, 5)."""
    t0 = time.perf_counter()
    if planner not in PLANNERS:
        raise ValueError(f"unknown planner {planner!r}; choose from {', '.join(PLANNERS)}")
    start = (float(start[0]), float(start[1]))
    goal = (float(goal[0]), float(goal[1]))
    if planner in GUIDED:
        return guided_plan(grid, start, goal, planner, seed, config, t0)
    result = swarm_plan(grid, start, goal, planner, seed, config, t0)
    if result.feasible or not config.fallback or planner in NEVER_FALLS_BACK or result.reason not in FALLS_BACK_ON:
        return result
    # the guide's search kernel (and numba) load once per process, apart from the planning time
    load_s = warm_up_guided()
    guided = guided_plan(grid, start, goal, FALLBACK_PLANNER, seed, config, t0 + load_s)
    return replace(guided, load_ms=load_s * 1e3, evaluations=guided.evaluations + result.evaluations,
                   handed_over=f"{planner}: {result.reason}")


def warm_up_guided() -> float:
    """Load the guided planner's kernels (the guide's A*, the path cost) now; seconds it took
    (about 0 once loaded)."""
    from wolfnav.planner import guide
    from wolfnav.planner import pathcost as pc

    t = time.perf_counter()
    guide.warm_up()
    pc.warm_up()  # numba is in now: the path-cost kernel costs little more
    return time.perf_counter() - t


# The plan the paper's way failed for want of room that the robot itself may have: the costmap's
# planner decides (lethal only inside the robot radius).
FALLS_BACK_ON = ("no_feasible_path", "unreachable", "start_occupied", "goal_occupied")
FALLBACK_PLANNER = "gsgwo-guided"
NEVER_FALLS_BACK = ("gsgwo-paper",)


def swarm_plan(grid: Grid | None, start, goal, planner: str, seed: int, config: PlannerConfig,
               t0: float) -> PlanResult:
    """The paper's way: W waypoints optimized against r + margin as a wall (PathCost)."""
    reason = check_endpoints(grid, start, goal, config.inflation_m)
    if reason:
        return _fail(planner, seed, reason, t0)
    rng = np.random.default_rng(seed)
    lower_xy, upper_xy = _search_box(grid, config.waypoints)
    base = reference_points(start, goal, config.waypoints) if config.relative else np.zeros(2 * config.waypoints)
    if config.frame == "line":
        frame = line_frame(start, goal)
        lower, upper = _line_box(grid, start, goal, config.waypoints, base)
    elif config.frame == "xy":
        frame, lower, upper = None, lower_xy - base, upper_xy - base
    else:
        raise ValueError(f"unknown frame {config.frame!r}; choose line or xy")
    cost = PathCost(clearance_field(grid), start, goal, config.inflation_m, offset=base, frame=frame,
                    lookup=config.lookup)
    best = None
    evaluations = runs = 0
    for attempt in range(1 + max(config.restarts, 0)):
        init = initial_pack(start, goal, config.population, config.waypoints, lower_xy, upper_xy, rng,
                            config.bow_frac, config.jitter_frac)
        init = np.clip(cost.to_decision(init.reshape(config.population, -1, 2)), lower, upper)
        if best is not None and config.restart_seed > 0:
            init = seeded_pack(init, best.x, config.restart_seed, lower, upper, rng,
                               config.jitter_frac * math.dist(start, goal))
        iterations = config.iterations if attempt == 0 else max(1, round(config.restart_iterations * config.iterations))
        budget = plan_budget(config, t0, evaluations)
        if attempt > 0 and budget.spent(evaluations):
            break  # no budget left for a restart: the best so far is the answer
        res = optimizers.optimize(PLANNERS[planner], cost, lower, upper, config.population, iterations, rng, init,
                                  config.optimizer_config(planner), budget)
        evaluations += res.evaluations
        runs += 1
        if best is None or res.cost < best.cost:
            best = res
        P = cost.points(best.x)[0]
        if cost.feasible(P):
            break
    P = cost.points(best.x)[0]
    if not cost.feasible(P):
        return _fail(planner, seed, "no_feasible_path", t0, P, best.cost, evaluations, runs, best.curve)
    post = postprocess(P, cost, config, grid.resolution_m) if config.postprocess else P
    length = polyline_length(P)
    return PlanResult(planner, seed, True, "", P, length, float(best.cost), (time.perf_counter() - t0) * 1e3,
                      post, polyline_length(post), evaluations, runs, best.curve)


_SOFT: OrderedDict = OrderedDict()


def soft_costs(grid: Grid, inflation: Inflation) -> np.ndarray:
    """Per-cell soft cost per metre of the costmap, once per map content and zones (LRU)."""
    return _cached(_SOFT, (_grid_key(grid), inflation),
                   lambda: inflation.path_cost_per_m(clearance_field(grid).clearance_m))


def guide_path(grid: Grid, start, goal, inflation: Inflation, cost: PathCost) -> np.ndarray | None:
    """The guide (guide.py): A* over the non-lethal cells with the soft cost, as the polyline start,
    the start cell's centre, ..., the goal cell's centre, goal; collinear runs dropped, then
    shortcut (every new segment checked by `cost`). None: no way exists at this resolution."""
    field = clearance_field(grid)
    free = field.clearance_m >= inflation.inscribed_radius_m
    rc = grid.world_to_cell(np.array([start, goal], dtype=float))
    cells = astar_cells(free, soft_costs(grid, inflation), rc[0], rc[1])
    if cells is None:
        return None
    xs, ys = grid.cell_centers()
    pts = np.vstack([start, np.column_stack([xs[cells[:, 1]], ys[cells[:, 0]]]), goal])
    return shortcut(turning_points(pts), cost.segment_clear)


def guided_postprocess(P: np.ndarray, cost: PathCost, config: PlannerConfig, resolution_m: float) -> np.ndarray:
    """`postprocess` for a cost with soft zones: the cheapest feasible of the path, its shortcut,
    the shortcut refined and that shortcut again (a shortcut is shorter, but may pass closer)."""
    post = shortcut(P, cost.segment_clear)
    cands = [P, post]
    if config.refine:
        refined = refine(post, cost.cost_of_points, config.refine_step_m, 0.25 * resolution_m)
        cands += [refined, shortcut(refined, cost.segment_clear)]
    cands = [c for c in cands if cost.feasible(c)] or [P]
    costs = [float(cost.cost_of_points(c[None])[0]) for c in cands]
    return cands[int(np.argmin(costs))]


def guided_plan(grid: Grid | None, start, goal, planner: str, seed: int, config: PlannerConfig,
                t0: float) -> PlanResult:
    """GSGWO around a guide: complete (the guide decides reachability) and never worse than the
    guide. W = the guide's inner vertices; the decision vector is their offsets, each boxed to
    +-half its longer adjacent segment (at least 0.5 m); `guide_seed` of the pack starts on the
    guide (row 0 exactly, the others jittered by a tenth of the box), the rest uniform in it."""
    inflation = config.costmap()
    r = inflation.inscribed_radius_m
    reason = check_endpoints(grid, start, goal, r)
    if reason:
        return _fail(planner, seed, reason, t0)
    field = clearance_field(grid)
    soft = soft_costs(grid, inflation)
    probe = PathCost(field, start, goal, r, soft=soft)
    G = guide_path(grid, start, goal, inflation, probe)
    if G is None:
        return _fail(planner, seed, "unreachable", t0)
    guide_cost = float(probe.cost_of_points(G[None])[0])
    # the flag at the guide's cost: every path through the lethal zone costs more than the guide
    D = max(math.dist(start, goal), grid.resolution_m)
    weights = PathCostWeights(flag_per_m=max(1.0, guide_cost / D))
    rng = np.random.default_rng(seed)
    W = max(1, len(G) - 2)
    if len(G) == 2:  # a straight guide: one waypoint, on its middle
        G = np.vstack([G[0], 0.5 * (G[0] + G[1]), G[1]])
    base = G[1:-1].ravel()
    seg = np.hypot(*np.diff(G, axis=0).T)
    half = np.repeat(np.maximum(0.5 * np.maximum(seg[:-1], seg[1:]), 0.5), 2)
    lo_xy, hi_xy = _search_box(grid, W)
    lower = np.maximum(-half, lo_xy - base)
    upper = np.minimum(half, hi_xy - base)
    cost = PathCost(field, start, goal, r, weights=weights, offset=base, soft=soft)
    n = config.population
    init = rng.uniform(lower, upper, size=(n, 2 * W))
    k = min(n, max(1, round(config.guide_seed * n)))
    init[:k] = np.clip(rng.uniform(-0.1, 0.1, size=(k, 2 * W)) * half, lower, upper)
    init[0] = np.clip(0.0, lower, upper)
    res = optimizers.optimize(PLANNERS[planner], cost, lower, upper, n, config.guided_iterations, rng, init,
                              config.optimizer_config(planner), plan_budget(config, t0))
    # row 0 of the pack is the guide and the optimizer returns the best it evaluated, so P costs at
    # most the guide's cost; post-processing never adds cost. (Infeasible only if the guide were.)
    P = cost.points(res.x)[0]
    if not cost.feasible(P):
        P = G
    post = guided_postprocess(P, cost, config, grid.resolution_m) if config.postprocess else P
    return PlanResult(planner, seed, True, "", P, polyline_length(P), float(cost.cost_of_points(P[None])[0]),
                      (time.perf_counter() - t0) * 1e3, post, polyline_length(post), res.evaluations, 1,
                      res.curve)




@dataclass(frozen=True)
class SwarmPlanner:
    """Nav2-style plugin: configured once, then `create_plan(grid, start, goal, seed)` per request."""

    name: str = "gsgwo"
    config: PlannerConfig = PlannerConfig()

    def create_plan(self, grid: Grid | None, start, goal, seed: int = 0) -> PlanResult:
        return create_plan(grid, start, goal, self.name, seed, self.config)

    @property
    def clearance_m(self) -> float:
        """The clearance a start needs (below it: start_occupied)."""
        return self.config.clearance_needed_m(self.name)


def get_planner(name: str, **config) -> SwarmPlanner:
    """A planner by name ('gsgwo', 'gwo', 'pso'); keyword arguments override PlannerConfig fields."""
    if name not in PLANNERS:
        raise ValueError(f"unknown planner {name!r}; choose from {', '.join(PLANNERS)}")
    return SwarmPlanner(name, replace(PlannerConfig(), **config))
