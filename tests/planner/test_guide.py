"""The guide's A* (compiled and pure Python agree, unreachable is a proof) and the costmap zones."""
import math

import numpy as np
import pytest

from wolfnav.costmap import Inflation, for_robot
from wolfnav.planner import guide


def test_costmap_zones_follow_nav2s_inflation_layer():
    inf = Inflation(inscribed_radius_m=0.2, inflation_radius_m=0.55, cost_scaling_factor=10.0)
    d = np.array([-0.1, 0.0, 0.19, 0.2, 0.3, 0.549, 0.55, 2.0])
    assert inf.lethal(d).tolist() == [True, True, True, False, False, False, False, False]
    s = inf.soft_cost(d)
    assert s[3] == 1.0 and s[4] == pytest.approx(math.exp(-1.0)) and s[6] == 0.0 and s[7] == 0.0
    assert inf.nav2_cost(d).tolist() == [254, 254, 253, 252, 93, 8, 0, 0]
    assert for_robot(0.5).inflation_radius_m == pytest.approx(0.6)  # R >= r + 0.1


def test_compiled_and_python_astar_agree_and_unreachable_means_no_way():
    rng = np.random.default_rng(0)
    for _ in range(5):
        free = rng.random((40, 50)) > 0.3
        soft = rng.random((40, 50))
        free[0, 0] = free[-1, -1] = True
        a = guide._astar_loop(free, soft, 0, free.size - 1)
        b = guide._kernel()(free, soft, 0, free.size - 1)
        assert a[1] == pytest.approx(b[1]) and np.array_equal(a[0], b[0])
    free = np.ones((20, 20), bool)
    free[10, :] = False  # a wall across
    assert guide.astar_cells(free, np.zeros((20, 20)), (0, 0), (19, 19)) is None
    free[10, 7] = True  # a one-cell gap
    cells = guide.astar_cells(free, np.zeros((20, 20)), (0, 0), (19, 19))
    assert cells is not None and [10, 7] in cells.tolist()
    assert all(free[r, c] for r, c in cells)
    steps = np.abs(np.diff(cells, axis=0))
    assert steps.max() == 2 and (steps.min(axis=1) <= 1).all()  # 16-connected: the grid's 8 and knight moves
    for (r0, c0), (r1, c1) in zip(cells[:-1], cells[1:]):  # a knight move's two side cells are free too
        if abs(r1 - r0) + abs(c1 - c0) == 3:
            mr, mc = (r0 + r1) // 2 if abs(r1 - r0) == 2 else None, (c0 + c1) // 2 if abs(c1 - c0) == 2 else None
            sides = [(mr, c0), (mr, c1)] if mr is not None else [(r0, mc), (r1, mc)]
            assert all(free[r, c] for r, c in sides)
