"""PathCost with lookup="cell": the numba kernel (`_cells_loop` compiled) against the numpy version
it replaces, to the bit: same lengths, depth integrals, inside lengths and counts, so the same
costs and the same plans."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wolfnav.mapgrid import Grid
from wolfnav.mapserver.raster import rasterize
from wolfnav.planner import pathcost
from wolfnav.planner.core import PlannerConfig, create_plan, reference_points
from wolfnav.planner.pathcost import PathCost, clearance_field
from wolfnav.world.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def kernel():
    if os.environ.get("WOLFNAV_NUMBA") == "0":
        pytest.skip("WOLFNAV_NUMBA=0: the numpy path only")
    k = pathcost._cells_kernel()
    assert k, "numba is a dependency (pyproject.toml) and should import"
    return k


@pytest.fixture(scope="module")
def s1():
    sc = load_scenario("paper-s1")
    return sc, clearance_field(rasterize(sc, 0.05))


def both(field, start, goal, P, **kw):
    """measure() by the kernel and by numpy, each an outcome: the four arrays or the exception type."""
    out = []
    for jit in (True, False):
        cost = PathCost(field, start, goal, 0.3, jit=jit, **kw)
        try:
            out.append(cost.measure(P))
        except Exception as e:  # noqa: BLE001 - the numpy version's own failures, compared by type
            out.append(type(e))
    return out


def assert_identical(a, b):
    if isinstance(a, type) or isinstance(b, type):
        assert a == b
        return
    for u, v in zip(a, b):
        assert u.dtype == v.dtype and np.array_equal(u, v)


def box(field):
    """The planner's search box (`core._search_box`): the map less one cell on each side."""
    h, w = field.clearance_m.shape
    res, (x0, y0) = field.resolution_m, field.origin
    return np.array([x0 + res, y0 + res]), np.array([x0 + (w - 1) * res, y0 + (h - 1) * res])


def random_paths(rng, start, goal, n, w, lo, hi, spread):
    """n polylines start -> w waypoints -> goal: bows off the straight line, some uniform in the box."""
    base = reference_points(start, goal, w).reshape(w, 2)
    mid = base + rng.normal(0.0, spread, size=(n, w, 2))
    wild = rng.random(n) < 0.25
    mid[wild] = rng.uniform(lo, hi, size=(int(wild.sum()), w, 2))
    mid = np.clip(mid, lo, hi)
    P = np.empty((n, w + 2, 2))
    P[:, 0], P[:, -1], P[:, 1:-1] = start, goal, mid
    return P


def test_kernel_equals_numpy_on_random_batches(kernel, s1):
    sc, field = s1
    start, goal = sc.robot.start, sc.robot.goal
    lo, hi = box(field)
    rng = np.random.default_rng(7)
    inside = 0
    for w, spread, step in [(5, 1.0, None), (5, 3.0, None), (1, 2.0, None), (8, 1.5, None), (12, 1.0, 0.0137)]:
        for _ in range(40):
            P = random_paths(rng, start, goal, int(rng.integers(1, 30)), w, lo, hi, spread)
            a, b = both(field, start, goal, P, step_m=step)
            assert_identical(a, b)
            inside += int(a[3].sum())
    assert inside > 0  # the batches did cross obstacles


def test_kernel_equals_numpy_on_other_grids(kernel):
    rng = np.random.default_rng(3)
    for res, origin in [(0.1, (-3.3, 2.05)), (0.05, (0.0, 0.0)), (0.2, (1e3, -7.1))]:
        h, w = 60, 83
        occ = rng.random((h, w)) < 0.04
        grid = Grid(data=np.where(occ, 100, 0).astype(np.int8), resolution_m=res, origin=origin)
        field = clearance_field(grid)
        lo, hi = box(field)
        for _ in range(30):
            start, goal = rng.uniform(lo, hi), rng.uniform(lo, hi)
            P = random_paths(rng, start, goal, 10, 4, lo, hi, 5 * res)
            assert_identical(*both(field, start, goal, P))


def test_kernel_equals_numpy_in_plans(kernel, s1, monkeypatch):
    """Every cost call of real plans (converged packs graze obstacles) gives the same costs."""
    sc, field = s1
    plain = PathCost.__call__
    calls = []

    def checked(self, X):
        y = plain(self, X)
        ref = PathCost(self.field, self.start, self.goal, self.inflation_m, offset=self.offset, frame=self.frame,
                       jit=False, weights=self.weights, soft=self.soft)
        if self.soft is None:
            assert np.array_equal(y, plain(ref, X))
        else:  # the soft integral is summed in another order by numpy
            np.testing.assert_allclose(y, plain(ref, X), rtol=1e-12)
        calls.append(len(X))
        return y

    monkeypatch.setattr(PathCost, "__call__", checked)
    config = PlannerConfig(robot_radius_m=sc.robot.radius_m, iterations=40)
    grid = rasterize(sc, 0.05)
    for planner in ("gsgwo", "pso", "gsgwo-guided"):
        create_plan(grid, sc.robot.start, sc.robot.goal, planner, 1, config)
    assert len(calls) > 100


def test_off_the_map_falls_back_to_numpy(kernel, s1):
    sc, field = s1
    start, goal = sc.robot.start, sc.robot.goal
    # the map is [-1, 11] x [-1, 11]: off to the right (numpy: IndexError), below (numpy wraps the
    # negative index), on the upper edge, in the last cell, not finite
    for mid in ([13.0, 6.0], [6.0, -1.5], [11.0, 11.0], [10.99, 10.99], [np.nan, 3.0], [np.inf, 3.0]):
        P = np.array([[start, mid, goal], [start, [6.0, 6.0], goal]], dtype=float)
        with np.errstate(invalid="ignore"):
            assert_identical(*both(field, start, goal, P))


def test_pure_python_loop_equals_numpy(s1):
    """`_cells_loop` itself, not compiled (so this holds without numba too)."""
    sc, field = s1
    start, goal = sc.robot.start, sc.robot.goal
    P = random_paths(np.random.default_rng(11), start, goal, 3, 5, *box(field), 2.0)
    cost = PathCost(field, start, goal, 0.3, jit=False)
    seg_len, pen, in_len, in_count, _, ok = pathcost._cells_loop(
        P, float(field.origin[0]), float(field.origin[1]), field.resolution_m, cost.step_m, 0.3, field.clearance_m,
        pathcost._NO_SOFT)
    assert ok
    assert_identical((seg_len.reshape(3, -1).sum(axis=1), pen, in_len, in_count), cost.measure(P))


def test_a_fresh_process_loads_the_kernel_from_the_cache(kernel):
    code = "from wolfnav.planner import pathcost; print(pathcost.warm_up())"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    for _ in range(2):  # the first may compile (a new checkout, or pathcost.py changed)
        out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                             timeout=120)
        assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "cache"


def _fresh(code: str) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


PLAN_PAPER_S1 = """
import sys
from wolfnav.mapserver.raster import rasterize
from wolfnav.planner import pathcost
from wolfnav.planner.core import PlannerConfig, create_plan
from wolfnav.world.scenario import load_scenario
sc = load_scenario("paper-s1")
grid = rasterize(sc, 0.05)
pathcost.KERNEL_AFTER_S = {after}
plan = create_plan(grid, sc.robot.start, sc.robot.goal, "gsgwo", 0, PlannerConfig())
print(repr(plan.waypoints.tolist()), "numba" in sys.modules)
"""


def test_one_plan_costs_paths_in_numpy_and_a_long_job_switches_to_the_kernel_with_the_same_result(kernel):
    """A process whose numpy lookups have cost less than KERNEL_AFTER_S never imports numba (its load
    would cost more than the plans gain); one whose lookups reach it switches, to the same plan. (The
    budget is set apart from the default 0.4 s here: the time one plan takes depends on the load.)"""
    once = _fresh(PLAN_PAPER_S1.format(after=1e9))
    switched = _fresh(PLAN_PAPER_S1.format(after=0.0))
    assert once.endswith("False"), once
    assert switched.endswith("True"), switched
    assert once.rsplit(" ", 1)[0] == switched.rsplit(" ", 1)[0]


def test_a_lockstep_planner_service_never_loads_the_kernel_mid_run():
    """wolfnav.planner.node.no_kernel_mid_run: however long the numpy lookups have taken, the
    kernel is not loaded (a load mid-run outlasted the lockstep controller's wait for a replan)."""
    out = _fresh(PLAN_PAPER_S1.format(after=0.0).replace(
        "plan = create_plan", "from wolfnav.planner.node import no_kernel_mid_run; no_kernel_mid_run()\n"
        "pathcost._NUMPY_SPENT_S[0] = 1e9\nplan = create_plan"))
    assert out.endswith("False"), out


def test_soft_costs_kernel_equal_numpy(s1):
    """With a per-cell soft cost (wolfnav.costmap), kernel and numpy pay the same soft integral."""
    from wolfnav.costmap import for_robot
    sc, field = s1
    start, goal = sc.robot.start, sc.robot.goal
    soft = for_robot(0.2).path_cost_per_m(field.clearance_m)
    P = random_paths(np.random.default_rng(12), start, goal, 6, 5, *box(field), 2.0)
    a = PathCost(field, start, goal, 0.2, soft=soft, jit=False).measure_all(P)
    b = PathCost(field, start, goal, 0.2, soft=soft, jit=True).measure_all(P)
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, rtol=1e-12)
    assert (a[4] > 0).all()
