"""The seven benchmark functions of the paper's Table 1, batched: (N, dim) in, (N,) out.

f6 Ackley: Table 1 prints the range [-600, 600]; we use the usual [-32, 32] (the printed range is
Griewank's, most likely a copy slip). `TestFunction.bounds` is what the bench uses.

f1-f6 have their minimum at the origin, and GWO's move (1)-(7) is drawn toward the origin (Niu et
al., "The defect of the Grey Wolf optimization algorithm and its verification method",
Knowledge-Based Systems 171, 2019): there it converges far faster than on the same function moved
away from 0. `shifted(key)` is the function with its minimum at a fixed point o drawn uniformly in
80% of the box (CEC 2005's convention), so a comparison measures search, not the pull to 0.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np


def sphere(x: np.ndarray) -> np.ndarray:
    """f1 = sum x_i^2."""
    return np.sum(x * x, axis=1)


def schwefel_2_22(x: np.ndarray) -> np.ndarray:
    """f2 = sum |x_i| + prod |x_i|."""
    ax = np.abs(x)
    return np.sum(ax, axis=1) + np.prod(ax, axis=1)


def schwefel_1_2(x: np.ndarray) -> np.ndarray:
    """f3 = sum_i (sum_{j<=i} x_j)^2."""
    return np.sum(np.cumsum(x, axis=1) ** 2, axis=1)


def schwefel_2_21(x: np.ndarray) -> np.ndarray:
    """f4 = max_i |x_i|."""
    return np.max(np.abs(x), axis=1)


def rastrigin(x: np.ndarray) -> np.ndarray:
    """f5 = sum (x_i^2 - 10 cos(2 pi x_i) + 10)."""
    return np.sum(x * x - 10.0 * np.cos(2.0 * np.pi * x) + 10.0, axis=1)


def ackley(x: np.ndarray) -> np.ndarray:
    """f6 = -20 exp(-0.2 sqrt(mean x^2)) - exp(mean cos(2 pi x)) + 20 + e."""
    return (-20.0 * np.exp(-0.2 * np.sqrt(np.mean(x * x, axis=1)))
            - np.exp(np.mean(np.cos(2.0 * np.pi * x), axis=1)) + 20.0 + np.e)


def six_hump_camel(x: np.ndarray) -> np.ndarray:
    """f7 = 4x1^2 - 2.1x1^4 + x1^6/3 + x1 x2 - 4x2^2 + 4x2^4 (2-D, minimum -1.0316)."""
    x1, x2 = x[:, 0], x[:, 1]
    return 4 * x1**2 - 2.1 * x1**4 + x1**6 / 3 + x1 * x2 - 4 * x2**2 + 4 * x2**4


@dataclass(frozen=True)
class TestFunction:
    key: str  # "f1" .. "f7"
    name: str
    fn: Callable[[np.ndarray], np.ndarray]
    dim: int
    bound: float  # symmetric box [-bound, bound] in every dimension
    minimum: float

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.full(self.dim, -self.bound), np.full(self.dim, self.bound)


FUNCTIONS: dict[str, TestFunction] = {f.key: f for f in (
    TestFunction("f1", "Sphere", sphere, 30, 100.0, 0.0),
    TestFunction("f2", "Schwefel 2.22", schwefel_2_22, 30, 10.0, 0.0),
    TestFunction("f3", "Schwefel 1.2", schwefel_1_2, 30, 100.0, 0.0),
    TestFunction("f4", "Schwefel 2.21", schwefel_2_21, 30, 100.0, 0.0),
    TestFunction("f5", "Rastrigin", rastrigin, 30, 5.12, 0.0),
    TestFunction("f6", "Ackley", ackley, 30, 32.0, 0.0),
    TestFunction("f7", "Six-hump camel back", six_hump_camel, 2, 5.0, -1.031628453489877),
)}


SHIFT_SEED = 2005  # the shift vectors are fixed: every run and every optimizer sees the same o
SHIFT_FRACTION = 0.8  # o uniform in +-0.8 bound per dimension


def shift_vector(key: str) -> np.ndarray:
    """The fixed optimum o of `shifted(key)` (one generator per function, seeded by SHIFT_SEED)."""
    f = FUNCTIONS[key]
    rng = np.random.default_rng([SHIFT_SEED, int(key[1:])])
    return rng.uniform(-SHIFT_FRACTION * f.bound, SHIFT_FRACTION * f.bound, f.dim)


def shifted(key: str) -> TestFunction:
    """f(x - o): FUNCTIONS[key] with its minimum moved from the origin to `shift_vector(key)` (same box,
    same minimum value). f7 (minima off the origin already) is returned unchanged."""
    f = FUNCTIONS[key]
    if f.minimum != 0.0:
        return f
    o = shift_vector(key)
    return replace(f, name=f"shifted {f.name}", fn=lambda x, fn=f.fn, o=o: fn(x - o))
