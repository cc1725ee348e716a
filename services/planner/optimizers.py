"""Population optimizers: GWO, the paper's GSGWO (and its ablations GWO1, GWO2), and PSO.

All minimise a *batch* cost: `cost(X)` takes an (N, dim) array and returns N costs, so one call
evaluates the whole pack. Randomness comes only from the numpy Generator passed in: same seed,
same result. Positions are clipped to the box [lower, upper] after every move.

Entry calls: `gwo(...)`, `gsgwo(...)`, `pso(...)`, or `optimize(name, ...)` with a name of
`OPTIMIZERS`. Each returns an `OptResult` (best x, best cost, convergence curve, evaluations).
Formula numbers are those of Liu et al., Electronics 2025, 14(2), 302 (docs/formulas.md).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from wolfnav.params import param

BatchCost = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Budget:
    """Where an optimizer run may stop before its K iterations, checked after each iteration:
    at `evaluations` cost evaluations (deterministic: the same seed gives the same result) or at
    the time.perf_counter() `deadline` (a wall-clock cap: the best so far, machine-dependent).
    None: no such limit."""
    evaluations: int | None = None
    deadline: float | None = None

    def spent(self, evaluations: int) -> bool:
        return ((self.evaluations is not None and evaluations >= self.evaluations)
                or (self.deadline is not None and time.perf_counter() >= self.deadline))


NO_BUDGET = Budget()


@dataclass
class OptResult:
    x: np.ndarray  # (dim,) best position ever evaluated
    cost: float  # its cost
    curve: np.ndarray  # (iterations,) best-ever cost after each iteration
    evaluations: int  # cost evaluations spent (rows passed to `cost`)
    name: str


@dataclass(frozen=True)
class GSGWOConfig:
    """Switches and constants of GSGWO (Table 2 values). All three switches off is plain GWO."""

    sigmoid_factor: bool = param(True, "improvement 1, formula (8); off: linear a from 2 to 0")
    crossover_mutation: bool = param(True, "improvement 2, formulas (9)-(16)")
    annealing: bool = param(True, "improvement 3, formulas (17)-(20)")
    a1: float = param(0.0, "a1 of (8), Table 2")
    a2: float = param(2.0, "a2 of (8), Table 2")
    s_max: float = param(20.0, "Smax of (8), Table 2 (gsgwo: 10, ours, README)")
    pc1: float = param(0.8, "Pc1 of (12), Table 2")
    pc2: float = param(0.08, "Pc2 of (12), Table 2")
    pm1: float = param(0.5, "Pm1 of (13), Table 2")
    pm2: float = param(0.05, "Pm2 of (13), Table 2")
    cooling: float = param(0.85, "λ of (18), Table 2")
    # Readings where the paper is not clear (docs/formulas.md); the defaults are the strict ones.
    t0: str = param("alpha", "(17) T0 = |f_alpha| / ln 5 (alpha), or the pack's spread (mean - alpha) / ln 5",
                    choices=("alpha", "spread"))
    mutation: str = param("uniform", "(14) y_n uniform in the bounds; local: uniform in x_n +- (a/a2) half-width; "
                          "pack: uniform in [min, max] of component n over the pack",
                          choices=("uniform", "local", "pack"))
    offspring: str = param("moved", "cross/mutate the moved pack (one more cost call per iteration); before: the "
                           "pack before the move; inplace: the moved pack itself, merged with the pack before "
                           "the move (2N -> best N)", choices=("moved", "before", "inplace"))
    mutation_centre: str = param("self", "local mutation around the wolf's own x_n (self) or the alpha's",
                                 choices=("self", "alpha"))


# The paper's Table 3 columns: GWO1 = crossover/mutation + annealing, GWO2 = convergence factor only,
# all with the strict readings (GSGWOConfig() defaults, Table 2). "gsgwo-paper" is the paper's GSGWO
# as written; "gsgwo" is our default, the same algorithm with one reading changed: Smax = 10 in (8)
# instead of Table 2's 20, so a(k) falls over ~K/3 instead of ~K/5 and the pack does not freeze from
# k = 0.6 K on (a(0.6 K) = 0.24 instead of 0.036; a(K) = 9e-5). Measured: README.md.
PAPER_GSGWO = GSGWOConfig()
IMPROVED_GSGWO = GSGWOConfig(s_max=10.0)
VARIANTS: dict[str, GSGWOConfig] = {
    "gwo": GSGWOConfig(sigmoid_factor=False, crossover_mutation=False, annealing=False),
    "gwo1": GSGWOConfig(sigmoid_factor=False),
    "gwo2": GSGWOConfig(crossover_mutation=False, annealing=False),
    "gsgwo-paper": PAPER_GSGWO,
    "gsgwo": IMPROVED_GSGWO,
}


# --- GWO building blocks --------------------------------------------------------------------

def linear_factor(k: float, iterations: int, a_max: float = 2.0) -> float:
    """Plain GWO: a falls linearly from a_max at k = 0 to 0 at k = K (Sec. 2)."""
    return a_max * (1.0 - k / iterations)


def sigmoid_factor(k: float, iterations: int, a1: float = 0.0, a2: float = 2.0, s_max: float = 20.0) -> float:
    """Formula (8): a(k) = a1 + (a2 - a1) / (1 + exp(s_max (2k - K) / K)).

    Reading: a1 the lower and a2 the upper bound, so a(0) ~ a2, a(K/2) = (a1 + a2)/2, a(K) ~ a1.
    """
    z = s_max * (2.0 * k - iterations) / iterations
    return a1 + (a2 - a1) / (1.0 + math.exp(z))


def gwo_move(X: np.ndarray, leaders: np.ndarray, a: float, rng: np.random.Generator) -> np.ndarray:
    """Formulas (1)-(7) for the whole pack at once.

    leaders: (3, dim) alpha, beta, delta. For each leader L: D = |C L - X|, X_L = L - A D with
    A = 2a r1 - a, C = 2 r2 (r1, r2 uniform per wolf, leader and dimension); X' = mean of the X_L.
    """
    n, dim = X.shape
    r1 = rng.random((3, n, dim))
    r2 = rng.random((3, n, dim))
    A = 2.0 * a * r1 - a
    C = 2.0 * r2
    L = leaders[:, None, :]
    D = np.abs(C * L - X[None])
    X3 = L - A * D
    return (X3[0] + X3[1] + X3[2]) / 3.0  # = np.mean(X3, axis=0), without its overhead


# --- GSGWO improvement 2: adaptive crossover and mutation -----------------------------------

def adaptive_probability(goodness: np.ndarray, g_avg: float, g_max: float, p_hi: float, p_lo: float) -> np.ndarray:
    """Formulas (15)/(16): P = (p_hi + p_lo)/2 cos(pi/2 (g - g_avg)/(g_max - g_avg)) for g >= g_avg,
    else p_hi.

    Reading (docs/formulas.md): g is a goodness (larger is better; we pass the negated cost), g_avg and
    g_max the pack's mean and best. Taken literally the cosine reaches 0 at the best wolf, below the
    stated lower bound, so the result is clamped to [p_lo, p_hi]. A pack of equal wolves
    (g_max == g_avg) gets the middle value (p_hi + p_lo)/2.
    """
    g = np.asarray(goodness, dtype=float)
    span = g_max - g_avg
    ratio = (g - g_avg) / span if span > 0 else np.zeros_like(g)
    # np.minimum(np.maximum(.)) is np.clip without its per-call overhead (this runs twice an iteration)
    p = 0.5 * (p_hi + p_lo) * np.cos(0.5 * np.pi * np.minimum(np.maximum(ratio, 0.0), 1.0))
    return np.where(g >= g_avg, np.minimum(np.maximum(p, p_lo), p_hi), p_hi)


def _draw_operators(X: np.ndarray, costs: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                    rng: np.random.Generator, cfg: GSGWOConfig, scale: float, alpha: np.ndarray | None):
    """The random draws of (9)-(16) on the pack X: (pairs that cross (P, 2), their positions n (P,),
    mutants (M,), their positions (M,), the mutated values (M,))."""
    n, dim = X.shape
    goodness = -costs
    g_avg, g_max = float(goodness.sum() / n), float(goodness.max())  # = np.mean, np.max, cheaper
    pairs = rng.permutation(n)[: n - n % 2].reshape(-1, 2)
    cross, c_pos = pairs[:0], np.zeros(0, dtype=np.int64)
    if len(pairs):
        pc = adaptive_probability(np.maximum(goodness[pairs[:, 0]], goodness[pairs[:, 1]]),
                                  g_avg, g_max, cfg.pc1, cfg.pc2)
        cross = pairs[rng.random(len(pairs)) < pc]
        c_pos = rng.integers(0, dim, size=len(cross))
    pm = adaptive_probability(goodness, g_avg, g_max, cfg.pm1, cfg.pm2)
    mutants = np.flatnonzero(rng.random(n) < pm)
    m_pos = rng.integers(0, dim, size=len(mutants))
    values = X[mutants, m_pos]
    if len(mutants):
        if cfg.mutation == "pack":  # uniform in the pack's own range of component n
            values = rng.uniform(X.min(axis=0)[m_pos], X.max(axis=0)[m_pos])
        elif cfg.mutation == "local":
            centre = values if cfg.mutation_centre == "self" or alpha is None else alpha[m_pos]
            half = 0.5 * scale * (upper[m_pos] - lower[m_pos])
            values = np.clip(centre + rng.uniform(-half, half), lower[m_pos], upper[m_pos])
        else:
            values = rng.uniform(lower[m_pos], upper[m_pos])
    return cross, c_pos, mutants, m_pos, values


def crossover_mutation(X: np.ndarray, costs: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                       rng: np.random.Generator, cfg: GSGWOConfig, scale: float = 1.0,
                       alpha: np.ndarray | None = None) -> np.ndarray:
    """Formulas (9)-(14): the offspring X' of one generation (only the wolves that changed).

    Crossover: the pack is paired at random; a pair (X1, X2) crosses with probability Pc of the
    better parent's goodness (docs/formulas.md) by exchanging the one component at a random position n,
    as (12)/(13) print it. Mutation: each wolf X3, with its own Pm, yields a copy whose component n
    is uniform in the bounds (14). Unchanged copies are left out so the merge keeps no duplicates.
    With cfg.mutation == "local" (not the paper's) component n is instead uniform in
    c_n +- scale (upper_n - lower_n)/2, clipped to the bounds, c the wolf itself
    (cfg.mutation_centre "self") or `alpha` ("alpha", drawn near the alpha): scale = a/a2 shrinks
    the mutation with the convergence factor, so late mutants refine the pack.
    """
    cross, c_pos, mutants, m_pos, values = _draw_operators(X, costs, lower, upper, rng, cfg, scale, alpha)
    kids = []
    if len(cross):
        c1, c2 = X[cross[:, 0]].copy(), X[cross[:, 1]].copy()
        rows = np.arange(len(cross))
        c1[rows, c_pos], c2[rows, c_pos] = X[cross[:, 1], c_pos], X[cross[:, 0], c_pos]
        kids += [c1, c2]
    if len(mutants):
        m = X[mutants].copy()
        m[np.arange(len(mutants)), m_pos] = values
        kids.append(m)
    return np.concatenate(kids) if kids else np.empty((0, X.shape[1]))


def crossover_mutation_inplace(X: np.ndarray, costs: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                               rng: np.random.Generator, cfg: GSGWOConfig, scale: float = 1.0,
                               alpha: np.ndarray | None = None) -> np.ndarray:
    """Formulas (9)-(16) applied to the pack itself (reading `offspring="inplace"`): a copy X' of X
    (N rows) in which the crossed pairs exchange component n and the mutated wolves get a new
    component n (mutation as in `crossover_mutation`). `costs` are those of the wolves' parents
    (the pack before the GWO move: the moved wolves are not evaluated yet), so Pc/Pm (15)/(16)
    rank a wolf by where it came from.
    """
    cross, c_pos, mutants, m_pos, values = _draw_operators(X, costs, lower, upper, rng, cfg, scale, alpha)
    out = X.copy()
    out[cross[:, 0], c_pos], out[cross[:, 1], c_pos] = X[cross[:, 1], c_pos], X[cross[:, 0], c_pos]
    out[mutants, m_pos] = values
    return out


# --- GSGWO improvement 3: simulated annealing on the alpha ----------------------------------

def initial_temperature(alpha_cost: float) -> float:
    """Formula (17): T0 = f_g / ln 5. Reading: |f_g| so that a negative cost still gives T0 > 0."""
    return max(abs(alpha_cost), 1e-300) / math.log(5.0)


def metropolis_accept(candidate_cost: float, alpha_cost: float, temperature: float, r: float) -> bool:
    """Formulas (19)/(20): a better candidate always becomes alpha; a worse one when
    P = exp(-(f_p - f_g)/T) >= r, r uniform in [0, 1)."""
    if candidate_cost < alpha_cost:
        return True
    if temperature <= 0.0:
        return False
    return math.exp(-(candidate_cost - alpha_cost) / temperature) >= r


# --- the GWO family ---------------------------------------------------------------------------

def _initial_pack(lower, upper, n, rng, init):
    if init is not None:
        return np.clip(np.array(init, dtype=float), lower, upper)
    return rng.uniform(lower, upper, size=(n, len(lower)))


def gwo_family(cost: BatchCost, lower, upper, n: int, iterations: int, rng: np.random.Generator,
               cfg: GSGWOConfig = GSGWOConfig(), init: np.ndarray | None = None, name: str = "gsgwo",
               budget: Budget = NO_BUDGET) -> OptResult:
    """GWO with any subset of the three GSGWO improvements (Sec. 2 and 3).

    Each iteration k = 0 .. K-1: a(k) (linear, or (8)); every wolf moves by (1)-(7) around the
    leaders; then, with crossover/mutation on, offspring (9)-(16) are merged with the pack and the
    better N go on. Leaders: without annealing, alpha/beta/delta are the best three of the old
    leaders and the new pack (Mirjalili's GWO, so alpha is the best ever). With annealing, in the
    late stage a(k) < 1 (our reading: the exploitation phase) the new generation's best wolf
    replaces alpha by the Metropolis rule (19)/(20) at temperature T (T0 by (17) when the late stage
    begins, then T <- lambda T (18) per iteration); beta and delta are the best two of the rest.
    The best solution ever evaluated is kept apart and returned.

    Readings of the merge (cfg.offspring; README.md has the measurements): "moved" (default) crosses
    and mutates the moved pack and evaluates only the changed copies (~1.75 N evaluations per
    iteration on the benchmarks); "inplace" crosses and mutates the moved pack itself (X', N rows,
    `crossover_mutation_inplace`) and merges it with the pack before the move X, the better N going
    on: N evaluations per iteration, as GWO. On the origin-centred sphere no reading with a(K) ~ 0
    beats GWO at equal evaluations: the sigmoid (8) leaves a ~ 0 from k ~ 0.6 K and the pack stalls
    near 1e-31, while GWO's pull to the origin takes it to ~1e-67; with the minimum shifted off the
    origin GSGWO wins by two orders of magnitude (testfunctions.shifted, README.md).
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    X = _initial_pack(lower, upper, n, rng, init)
    f = np.asarray(cost(X), dtype=float)
    evaluations = len(X)
    order = np.argsort(f, kind="stable")
    leaders, leader_f = X[order[:3]].copy(), f[order[:3]].copy()
    if len(leaders) < 3:  # tiny packs: repeat the best
        leaders = np.resize(leaders, (3, X.shape[1]))
        leader_f = np.resize(leader_f, 3)
    best_x, best_f = leaders[0].copy(), float(leader_f[0])
    temperature = None
    curve = np.empty(iterations)
    for k in range(iterations):
        if cfg.sigmoid_factor:
            a = sigmoid_factor(k, iterations, cfg.a1, cfg.a2, cfg.s_max)
        else:
            a = linear_factor(k, iterations, cfg.a2)
        scale = a / cfg.a2 if cfg.a2 else 1.0
        if cfg.crossover_mutation and cfg.offspring.startswith("inplace"):
            moved = np.minimum(np.maximum(gwo_move(X, leaders, a, rng), lower), upper)
            moved = crossover_mutation_inplace(moved, f, lower, upper, rng, cfg, scale, leaders[0])
            fm = np.asarray(cost(moved), dtype=float)
            evaluations += len(moved)
            if cfg.offspring == "inplace":
                both, fb = np.concatenate([X, moved]), np.concatenate([f, fm])
                keep = np.argsort(fb, kind="stable")[:n]
                X, f = both[keep], fb[keep]
            else:
                X, f = moved, fm
        elif cfg.crossover_mutation and cfg.offspring == "before":
            # offspring of the pack as it entered this iteration (its costs are known), evaluated in
            # the same call as the moved pack: one cost call per iteration, the same count
            kids = crossover_mutation(X, f, lower, upper, rng, cfg, scale)
            X = np.minimum(np.maximum(gwo_move(X, leaders, a, rng), lower), upper)
            both = np.concatenate([X, kids]) if len(kids) else X
            fb = np.asarray(cost(both), dtype=float)
            evaluations += len(both)
            keep = np.argsort(fb, kind="stable")[:n]
            X, f = both[keep], fb[keep]
        else:
            X = np.minimum(np.maximum(gwo_move(X, leaders, a, rng), lower), upper)
            f = np.asarray(cost(X), dtype=float)
            evaluations += len(X)
            if cfg.crossover_mutation:
                kids = crossover_mutation(X, f, lower, upper, rng, cfg, scale, leaders[0])
                if len(kids):
                    kf = np.asarray(cost(kids), dtype=float)
                    evaluations += len(kids)
                    X, f = np.concatenate([X, kids]), np.concatenate([f, kf])
                    keep = np.argsort(f, kind="stable")[:n]
                    X, f = X[keep], f[keep]
        i_best = int(np.argmin(f))
        if f[i_best] < best_f:
            best_x, best_f = X[i_best].copy(), float(f[i_best])
        pool_x = np.concatenate([leaders, X])
        pool_f = np.concatenate([leader_f, f])
        if cfg.annealing and a < 1.0:
            if temperature is None:
                if cfg.t0 == "spread":
                    temperature = max(float(np.mean(f)) - float(leader_f[0]), 1e-300) / math.log(5.0)
                else:
                    temperature = initial_temperature(float(leader_f[0]))
            accept = metropolis_accept(float(f[i_best]), float(leader_f[0]), temperature, float(rng.random()))
            alpha_row = 3 + i_best if accept else 0
            temperature *= cfg.cooling
            rest = np.arange(len(pool_f))
            rest = rest[rest != alpha_row]  # = np.delete(rest, alpha_row), cheaper
            rest = rest[np.argsort(pool_f[rest], kind="stable")[:2]]
            chosen = np.concatenate([[alpha_row], rest])
        else:
            chosen = np.argsort(pool_f, kind="stable")[:3]
        leaders, leader_f = pool_x[chosen].copy(), pool_f[chosen].copy()
        curve[k] = best_f
        if budget.spent(evaluations):
            curve = curve[:k + 1]
            break
    return OptResult(best_x, best_f, curve, evaluations, name)


def gwo(cost: BatchCost, lower, upper, n: int, iterations: int, rng: np.random.Generator,
        init: np.ndarray | None = None) -> OptResult:
    """Plain GWO (formulas 1-7, a linear from 2 to 0)."""
    return gwo_family(cost, lower, upper, n, iterations, rng, VARIANTS["gwo"], init, "gwo")


def gsgwo(cost: BatchCost, lower, upper, n: int, iterations: int, rng: np.random.Generator,
          init: np.ndarray | None = None, cfg: GSGWOConfig = GSGWOConfig()) -> OptResult:
    """GSGWO: GWO with all three improvements of Sec. 3 (formulas 8-20); cfg defaults to the strict
    readings (= optimize("gsgwo-paper")); optimize("gsgwo") uses IMPROVED_GSGWO."""
    return gwo_family(cost, lower, upper, n, iterations, rng, cfg, init, "gsgwo")


# --- PSO ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PSOConfig:
    """Standard inertia-weight PSO (Shi and Eberhart 1998)."""

    w_start: float = param(0.9, "inertia weight at the first iteration ...")
    w_end: float = param(0.4, "... falling linearly to this at the last")
    c1: float = param(2.0, "cognitive (own best) acceleration")
    c2: float = param(2.0, "social (swarm best) acceleration")
    v_max_frac: float = param(0.2, "velocity clamp per dimension, as a fraction of (upper - lower)")


def pso(cost: BatchCost, lower, upper, n: int, iterations: int, rng: np.random.Generator,
        init: np.ndarray | None = None, cfg: PSOConfig = PSOConfig(), budget: Budget = NO_BUDGET) -> OptResult:
    """v <- w v + c1 r1 (pbest - x) + c2 r2 (gbest - x), |v| <= v_max; x <- clip(x + v).

    Velocities start uniform in [-v_max, v_max]; r1, r2 uniform per particle and dimension.
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    v_max = cfg.v_max_frac * (upper - lower)
    X = _initial_pack(lower, upper, n, rng, init)
    V = rng.uniform(-v_max, v_max, size=X.shape)
    f = np.asarray(cost(X), dtype=float)
    evaluations = len(X)
    pbest, pbest_f = X.copy(), f.copy()
    g = int(np.argmin(f))
    gbest, gbest_f = X[g].copy(), float(f[g])
    curve = np.empty(iterations)
    for k in range(iterations):
        w = cfg.w_start + (cfg.w_end - cfg.w_start) * k / max(iterations - 1, 1)
        r1, r2 = rng.random(X.shape), rng.random(X.shape)
        V = np.clip(w * V + cfg.c1 * r1 * (pbest - X) + cfg.c2 * r2 * (gbest - X), -v_max, v_max)
        X = np.clip(X + V, lower, upper)
        f = np.asarray(cost(X), dtype=float)
        evaluations += len(X)
        better = f < pbest_f
        pbest[better], pbest_f[better] = X[better], f[better]
        g = int(np.argmin(pbest_f))
        if pbest_f[g] < gbest_f:
            gbest, gbest_f = pbest[g].copy(), float(pbest_f[g])
        curve[k] = gbest_f
        if budget.spent(evaluations):
            curve = curve[:k + 1]
            break
    return OptResult(gbest, gbest_f, curve, evaluations, "pso")


def optimize(name: str, cost: BatchCost, lower, upper, n: int, iterations: int, rng: np.random.Generator,
             init: np.ndarray | None = None, cfg: GSGWOConfig | PSOConfig | None = None,
             budget: Budget = NO_BUDGET) -> OptResult:
    """Run the optimizer called `name` (one of OPTIMIZERS), with `cfg` instead of its own
    configuration when given (a parameters file's `gsgwo` or `pso`), stopping early at `budget`."""
    if name == "pso":
        return pso(cost, lower, upper, n, iterations, rng, init, cfg or PSOConfig(), budget)
    if name not in VARIANTS:
        raise ValueError(f"unknown optimizer {name!r}; choose from {', '.join(OPTIMIZERS)}")
    return gwo_family(cost, lower, upper, n, iterations, rng, cfg or VARIANTS[name], init, name, budget)


OPTIMIZERS = (*VARIANTS, "pso")
