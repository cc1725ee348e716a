"""The exact shortest path (wolfnav.bench.shortest, the yardstick of `wolfnav bench planning`)
against closed forms: tangents and arcs around one grown shape."""
import math

import numpy as np
import pytest

from wolfnav.bench.shortest import shortest_path
from wolfnav.world.model import Obstacle


def test_exact_shortest_around_one_disc():
    disc = Obstacle(index=0, kind="circle", center=(5.0, 5.0), radius_m=1.0)
    sp = shortest_path([disc], (0, 0, 10, 10), (2.0, 5.0), (8.0, 5.0), inflation_m=0.3)
    rho, d = 1.3, 3.0
    expect = 2 * math.sqrt(d * d - rho * rho) + rho * (math.pi - 2 * math.acos(rho / d))
    assert sp.length_m == pytest.approx(expect, rel=2e-4)
    assert sp.length_m >= expect
    clear = shortest_path([disc], (0, 0, 10, 10), (2.0, 8.0), (8.0, 8.0), inflation_m=0.3)
    assert clear.length_m == pytest.approx(6.0) and len(clear.points) == 2


def test_exact_shortest_around_a_rotated_box():
    box = Obstacle(index=0, kind="box", center=(5.0, 5.0), size=(2.0, 2.0), angle_rad=math.pi / 4)
    sp = shortest_path([box], (0, 0, 10, 10), (1.0, 5.0), (9.0, 5.0), inflation_m=0.2)
    # a diamond with half-diagonal sqrt(2): the path goes over its top corner C = (5, 5 + sqrt 2),
    # grown into a cap of radius 0.2: two tangents from the ends to the cap and the arc between
    rho, d = 0.2, math.hypot(4.0, math.sqrt(2))
    theta = 2 * math.atan2(4.0, math.sqrt(2))  # angle at C between the two ends (through the box)
    expect = 2 * math.sqrt(d * d - rho * rho) + rho * (2 * math.pi - theta - 2 * math.acos(rho / d))
    assert sp.length_m == pytest.approx(expect, rel=2e-4)
    # over the top or (the same length) under the bottom corner
    assert np.abs(sp.points[:, 1] - 5.0).max() == pytest.approx(math.sqrt(2) + 0.2, abs=0.01)
