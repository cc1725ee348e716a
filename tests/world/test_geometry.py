"""The shared geometry (wolfnav.world.geometry): values on shapes small enough to check by hand."""
from __future__ import annotations

import math

import numpy as np
import pytest

from wolfnav.world.geometry import (box_sdf, circle_sdf, distance_to_polyline, polyline_length,
                                    segment_point_distance, wrap_angle)


def test_box_distance_is_exact_for_a_turned_box():
    # a 2 x 1 box turned 90°: it spans x in [-0.5, 0.5], y in [-1, 1]
    pts = np.array([[1.5, 0.0], [0.0, 3.0], [1.5, 2.0], [0.0, 0.0]])
    d = box_sdf(pts, (0.0, 0.0), (2.0, 1.0), math.pi / 2)
    assert d == pytest.approx([1.0, 2.0, math.hypot(1.0, 1.0), -0.5])


def test_circle_distance_is_negative_inside():
    assert circle_sdf(np.array([[3.0, 0.0], [1.0, 0.0]]), (1.0, 0.0), 0.5) == pytest.approx([1.5, -0.5])


def test_distance_to_polyline_values():
    P = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    assert distance_to_polyline((1.0, 1.0), P) == pytest.approx(1.0)
    assert distance_to_polyline((3.0, 3.0), P) == pytest.approx(np.sqrt(2))
    assert distance_to_polyline((-1.0, 0.0), P) == pytest.approx(1.0)
    assert distance_to_polyline((3.0, 4.0), P[:1]) == pytest.approx(5.0)  # one point: the distance to it


def test_a_zero_length_segment_is_its_point():
    d = segment_point_distance(np.array([[1.0, 1.0]]), np.zeros((1, 2)), (4.0, 5.0))
    assert d == pytest.approx([5.0])


def test_polyline_length_and_angle_wrapping():
    assert polyline_length(np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 6.0]])) == pytest.approx(7.0)
    assert polyline_length(np.array([[1.0, 1.0]])) == 0.0 and math.isnan(polyline_length(np.zeros((0, 2))))
    assert wrap_angle(np.array([3 * math.pi / 2, -3 * math.pi / 2, 0.5])) == pytest.approx(
        [-math.pi / 2, math.pi / 2, 0.5])
