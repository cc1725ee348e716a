"""Values of the optimizer building blocks (formulas 8, 15/16, 17-20) and of whole runs."""
import math

import numpy as np
import pytest

from wolfnav.planner import optimizers as opt
from wolfnav.bench.testfunctions import FUNCTIONS, shift_vector, shifted


def test_sigmoid_factor_at_start_middle_end():
    K = 100
    assert opt.sigmoid_factor(0, K) == pytest.approx(2.0 / (1.0 + math.exp(-20.0)), rel=1e-12)
    assert opt.sigmoid_factor(0, K) == pytest.approx(2.0, abs=1e-8)
    assert opt.sigmoid_factor(K / 2, K) == pytest.approx(1.0, abs=1e-12)
    assert opt.sigmoid_factor(K, K) == pytest.approx(2.0 / (1.0 + math.exp(20.0)), rel=1e-12)
    assert opt.sigmoid_factor(K, K) < 1e-8
    # bounds a1, a2 honoured
    assert opt.sigmoid_factor(K / 2, K, a1=0.5, a2=1.5) == pytest.approx(1.0)


def test_linear_factor():
    assert [opt.linear_factor(k, 100) for k in (0, 50, 100)] == [2.0, 1.0, 0.0]


def test_adaptive_probabilities_at_avg_max_and_below():
    g = np.array([-10.0, -2.0, 0.0, 1.0, 2.0])  # goodness; mean 0.0 ... computed below
    g_avg, g_max = 0.0, 2.0
    pc = opt.adaptive_probability(g, g_avg, g_max, 0.8, 0.08)
    assert pc[0] == pytest.approx(0.8) and pc[1] == pytest.approx(0.8)  # below average: upper bound
    assert pc[2] == pytest.approx(0.44)  # at the average: (Pc1 + Pc2)/2
    assert pc[3] == pytest.approx(0.44 * math.cos(math.pi / 4))  # halfway
    assert pc[4] == pytest.approx(0.08)  # at the best: cos = 0, clamped to the lower bound
    pm = opt.adaptive_probability(g, g_avg, g_max, 0.5, 0.05)
    assert pm[2] == pytest.approx(0.275) and pm[4] == pytest.approx(0.05) and pm[0] == pytest.approx(0.5)
    assert np.all((pc >= 0.08) & (pc <= 0.8))
    # a pack of equal wolves gets the middle value
    assert opt.adaptive_probability(np.ones(3), 1.0, 1.0, 0.8, 0.08) == pytest.approx([0.44] * 3)


def test_crossover_swaps_one_component_and_mutation_stays_in_bounds():
    rng = np.random.default_rng(1)
    X = np.arange(40, dtype=float).reshape(8, 5)
    costs = np.arange(8, dtype=float)
    lower, upper = np.full(5, -100.0), np.full(5, 100.0)
    always = opt.GSGWOConfig(pc1=1.0, pc2=1.0, pm1=0.0, pm2=0.0)
    kids = opt.crossover_mutation(X, costs, lower, upper, rng, always)
    assert len(kids) == 8  # four pairs, all crossed, two children each
    for kid in kids:
        src = np.flatnonzero(np.all(X == kid, axis=1))
        assert len(src) == 0  # every child differs from every parent ...
        diff = np.min(np.sum(X != kid, axis=1))
        assert diff == 1  # ... in exactly one component
    mutate = opt.GSGWOConfig(pc1=0.0, pc2=0.0, pm1=1.0, pm2=1.0)
    kids = opt.crossover_mutation(X, costs, lower, upper, rng, mutate)
    assert len(kids) == 8
    assert np.all((kids >= -100) & (kids <= 100))
    assert np.all(np.sum(kids != X, axis=1) == 1)  # row i mutates wolf i, one component


def test_metropolis_accepts_worse_alpha_with_exp_probability():
    assert opt.metropolis_accept(1.0, 2.0, 0.5, r=0.999)  # better: always
    rng = np.random.default_rng(7)
    f_g, f_p, T = 1.0, 1.3, 0.4
    p = math.exp(-(f_p - f_g) / T)  # 0.472
    draws = rng.random(20000)
    rate = np.mean([opt.metropolis_accept(f_p, f_g, T, r) for r in draws])
    assert rate == pytest.approx(p, abs=0.015)  # ~4 sigma of a binomial with n = 20000
    assert not opt.metropolis_accept(2.0, 1.0, 0.0, r=0.0)  # frozen: never worse


def test_initial_temperature_and_cooling():
    assert opt.initial_temperature(5.0) == pytest.approx(5.0 / math.log(5.0))
    assert opt.initial_temperature(-1.03) == pytest.approx(1.03 / math.log(5.0))
    assert opt.GSGWOConfig().cooling == 0.85


def test_functions_at_their_minima():
    for key in ("f1", "f2", "f3", "f4", "f5", "f6"):
        f = FUNCTIONS[key]
        assert f.fn(np.zeros((1, f.dim)))[0] == pytest.approx(0.0, abs=1e-12), key
    assert FUNCTIONS["f7"].fn(np.array([[0.0898, -0.7126]]))[0] == pytest.approx(-1.0316, abs=1e-4)
    assert FUNCTIONS["f2"].fn(np.array([[1.0, -2.0]]))[0] == 3.0 + 2.0
    assert FUNCTIONS["f3"].fn(np.array([[1.0, 2.0]]))[0] == 1.0 + 9.0


@pytest.mark.parametrize("name", opt.OPTIMIZERS)
def test_same_seed_same_result(name):
    f = FUNCTIONS["f5"]
    lo, hi = np.full(10, -5.12), np.full(10, 5.12)
    a = opt.optimize(name, f.fn, lo, hi, 20, 60, np.random.default_rng(3))
    b = opt.optimize(name, f.fn, lo, hi, 20, 60, np.random.default_rng(3))
    c = opt.optimize(name, f.fn, lo, hi, 20, 60, np.random.default_rng(4))
    assert np.array_equal(a.x, b.x) and a.cost == b.cost and np.array_equal(a.curve, b.curve)
    assert a.evaluations == b.evaluations
    assert not np.array_equal(a.x, c.x)
    assert len(a.curve) == 60 and np.all(np.diff(a.curve) <= 0)  # best-so-far never rises
    assert a.curve[-1] == a.cost == pytest.approx(f.fn(a.x[None])[0])


def test_evaluation_counts():
    f = FUNCTIONS["f1"]
    lo, hi = f.bounds
    assert opt.gwo(f.fn, lo, hi, 20, 30, np.random.default_rng(0)).evaluations == 20 * 31
    assert opt.pso(f.fn, lo, hi, 20, 30, np.random.default_rng(0)).evaluations == 20 * 31
    r = opt.gsgwo(f.fn, lo, hi, 20, 30, np.random.default_rng(0))
    assert r.evaluations > 20 * 31  # offspring are evaluated too


def test_bounds_respected_and_init_used():
    f = FUNCTIONS["f1"]
    lo, hi = np.full(4, 1.0), np.full(4, 2.0)  # optimum outside the box: best is the corner
    for name in opt.OPTIMIZERS:
        r = opt.optimize(name, f.fn, lo, hi, 10, 50, np.random.default_rng(0))
        assert np.all(r.x >= 1.0) and np.all(r.x <= 2.0)
        assert r.cost == pytest.approx(4.0, abs=0.05)
    init = np.full((10, 4), 1.0)  # already at the optimum of the box
    assert opt.gwo(f.fn, lo, hi, 10, 1, np.random.default_rng(0), init).cost == 4.0


def test_gsgwo_beats_gwo_on_rastrigin_at_the_papers_settings():
    """Table 2 settings (N = 50, dim 30, t_max = 500), equal iterations as the paper compares."""
    f = FUNCTIONS["f5"]
    lo, hi = f.bounds
    g = [opt.gsgwo(f.fn, lo, hi, 50, 500, np.random.default_rng(s)).cost for s in range(4)]
    w = [opt.gwo(f.fn, lo, hi, 50, 500, np.random.default_rng(s)).cost for s in range(4)]
    assert np.mean(g) < 1e-6 < np.mean(w)


def test_sphere_reaches_tiny_values():
    """Both GWO and GSGWO drive sphere (dim 30) below 1e-20 at Table 2's settings. GSGWO does
    *not* beat GWO here (its sigmoid a(k) is ~0 over the last third, freezing the pack); see
    services/planner/README.md."""
    f = FUNCTIONS["f1"]
    lo, hi = f.bounds
    for name in ("gwo", "gsgwo"):
        assert opt.optimize(name, f.fn, lo, hi, 50, 500, np.random.default_rng(0)).cost < 1e-20
    assert opt.pso(f.fn, lo, hi, 50, 500, np.random.default_rng(0)).cost < 10.0


def _equal_evaluations(key, seeds, name="gsgwo", shift=False):
    """name at N = 50, 500 iterations, and GWO given iterations = evaluations // N - 1, i.e. the
    same number of cost evaluations (N per iteration plus N for the initial pack). shift: the
    function with its minimum moved off the origin (testfunctions.shifted)."""
    f = shifted(key) if shift else FUNCTIONS[key]
    lo, hi = f.bounds
    g = [opt.optimize(name, f.fn, lo, hi, 50, 500, np.random.default_rng(s)) for s in seeds]
    w = [opt.gwo(f.fn, lo, hi, 50, r.evaluations // 50 - 1, np.random.default_rng(s)) for s, r in zip(seeds, g)]
    assert all(abs(r.evaluations - q.evaluations) < 50 for r, q in zip(g, w))
    return [r.cost for r in g], [r.cost for r in w]


def test_gsgwo_beats_gwo_on_shifted_sphere_at_equal_evaluations():
    """Sphere with its minimum moved off the origin: GSGWO (the paper's and ours) ends far below GWO
    in every run at equal evaluations (50 seeds: mean 7 against 968; README.md). The shifted
    functions are the fair test. On the paper's origin-centred f1 and f5 GWO ends lower at equal
    evaluations (its pull to the origin, next test): a documented measurement of
    `wolfnav bench functions`, not an acceptance line."""
    for name in ("gsgwo", "gsgwo-paper"):
        g, w = _equal_evaluations("f1", range(3), name, shift=True)
        assert max(g) < 30.0 < 200.0 < min(w)


def test_gwo_is_drawn_to_the_origin():
    """GWO's sphere result is its pull to 0, not search: the same budget reaches < 1e-30 with the
    minimum at the origin and stays > 100 with it at the fixed shift, on every seed."""
    f, s = FUNCTIONS["f1"], shifted("f1")
    lo, hi = f.bounds
    assert np.all(np.abs(shift_vector("f1")) <= 0.8 * f.bound) and s.fn(shift_vector("f1")[None])[0] == 0.0
    for seed in range(3):
        assert opt.gwo(f.fn, lo, hi, 50, 500, np.random.default_rng(seed)).cost < 1e-30
        assert opt.gwo(s.fn, lo, hi, 50, 500, np.random.default_rng(seed)).cost > 100.0


def test_inplace_reading_spends_gwo_evaluations():
    """offspring="inplace": the moved pack itself is crossed/mutated, N evaluations per iteration."""
    f = FUNCTIONS["f1"]
    lo, hi = f.bounds
    cfg = opt.GSGWOConfig(s_max=10.0, offspring="inplace")
    r = opt.gwo_family(f.fn, lo, hi, 20, 30, np.random.default_rng(0), cfg)
    assert r.evaluations == 20 * 31 and np.all(np.diff(r.curve) <= 0)
    assert r.cost == pytest.approx(f.fn(r.x[None])[0])
