"""The lidar against hand-computed ranges, its LaserScan conventions, limits and seeded noise."""
from __future__ import annotations

import math

import numpy as np
import pytest

from wolfnav.sim2d.lidar import LidarModel, Shapes
from wolfnav.world.robot import Lidar
from wolfnav.sim2d.world import Sim

ROOM = (-2.0, -2.0, 2.0, 2.0)


def shapes(circles=(), boxes=()):
    """circles: (x, y, r); boxes: (x, y, w, h, angle)."""
    c = np.array([(x, y) for x, y, _ in circles], float).reshape(-1, 2)
    r = np.array([rr for _, _, rr in circles], float)
    b = np.array([(x, y) for x, y, *_ in boxes], float).reshape(-1, 2)
    h = np.array([(w / 2, hh / 2) for _, _, w, hh, _ in boxes], float).reshape(-1, 2)
    a = np.array([ang for *_, ang in boxes], float)
    return Shapes(c, r, b, h, a)


def expected_room_and_disc(pose, disc, room, angles):
    """Scalar, textbook ray casting: walls of an axis-aligned room seen from inside, and one disc."""
    x, y, th = pose
    cx, cy, r = disc
    out = []
    for a in angles:
        dx, dy = math.cos(th + a), math.sin(th + a)
        best = math.inf
        for wall, o, d in ((room[0], x, dx), (room[2], x, dx), (room[1], y, dy), (room[3], y, dy)):
            if d != 0 and (wall - o) / d > 0:
                best = min(best, (wall - o) / d)
        # |p + t d - c|² = r²  →  t² + 2 t (p - c)·d + |p - c|² - r² = 0
        px, py = x - cx, y - cy
        bq = px * dx + py * dy
        cq = px * px + py * py - r * r
        if bq * bq - cq >= 0:
            t = -bq - math.sqrt(bq * bq - cq)
            if t > 0:
                best = min(best, t)
        out.append(best)
    return np.array(out)


def test_square_room_with_one_disc_matches_the_analytic_ranges():
    lidar = LidarModel(Lidar())
    pose = (0.3, -0.4, 0.5)
    disc = (1.0, 1.0, 0.3)
    got = lidar.scan(pose, shapes(circles=[disc]), ROOM)
    want = expected_room_and_disc(pose, disc, ROOM, lidar.angles)
    assert got.shape == (360,)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)
    assert np.isfinite(got).all()
    # The beam toward the disc's center sees its near surface.
    bearing = math.atan2(1.0 + 0.4, 1.0 - 0.3) - 0.5
    i = int(round((bearing - lidar.angle_min_rad) / lidar.angle_increment_rad))
    assert lidar.angles[i] == pytest.approx(bearing, abs=lidar.angle_increment_rad / 2)
    assert got[i] < math.hypot(0.7, 1.4) - 0.3 + 0.01


def test_laserscan_conventions_default_geometry():
    lidar = LidarModel(Lidar())
    assert lidar.angle_min_rad == -math.pi
    assert lidar.angle_increment_rad == pytest.approx(2 * math.pi / 360)
    assert lidar.angle_max_rad == pytest.approx(math.pi - 2 * math.pi / 360)
    assert (lidar.range_min_m, lidar.range_max_m, lidar.scan_period_s) == (0.05, 8.0, 0.1)
    # Counter-clockwise from behind: beam 180 straight ahead, 270 to the left, 90 to the right.
    pose = (0.0, 0.0, 0.0)
    left = lidar.scan(pose, shapes(circles=[(0.0, 1.0, 0.2)]), None)
    assert left[270] == pytest.approx(0.8, abs=1e-12)
    assert np.isinf(left[[0, 90, 180]]).all()
    # Turned to face +y, the same disc is straight ahead.
    ahead = lidar.scan((0.0, 0.0, math.pi / 2), shapes(circles=[(0.0, 1.0, 0.2)]), None)
    assert ahead[180] == pytest.approx(0.8, abs=1e-12)


def test_rotated_box_ranges():
    lidar = LidarModel(Lidar())
    # A unit square at (2, 0) turned 45°: its corner points at the robot.
    got = lidar.scan((0.0, 0.0, 0.0), shapes(boxes=[(2.0, 0.0, 1.0, 1.0, math.pi / 4)]), None)
    assert got[180] == pytest.approx(2.0 - math.sqrt(0.5), abs=1e-12)
    # Beam 5° up hits the upper-left face: the line through the corner (2 - √½, 0) at 45°.
    a = math.radians(5.0)
    cx = 2.0 - math.sqrt(0.5)  # that face is y = x - cx
    t = cx / (math.cos(a) - math.sin(a))
    assert got[185] == pytest.approx(t, abs=1e-9)
    # An axis-aligned box, beam straight ahead: its near face.
    got = lidar.scan((0.0, 0.0, 0.0), shapes(boxes=[(3.0, 0.0, 1.0, 2.0, 0.0)]), None)
    assert got[180] == pytest.approx(2.5, abs=1e-12)
    assert got[0] == math.inf


def test_no_return_is_inf_and_too_close_is_minus_inf():
    lidar = LidarModel(Lidar(range_max_m=3.0))
    got = lidar.scan((0.0, 0.0, 0.0), shapes(circles=[(0.0, 0.24, 0.2)]), (-5.0, -5.0, 5.0, 5.0))
    assert got[270] == -math.inf  # 0.04 m < range_min 0.05
    assert got[180] == math.inf  # the wall at 5 m is beyond range_max 3 m


def test_the_robot_does_not_see_itself_and_obstacles_hide_what_is_behind():
    sc_lidar = LidarModel(Lidar())
    two = shapes(circles=[(1.0, 0.0, 0.2), (2.0, 0.0, 0.5)])
    got = sc_lidar.scan((0.0, 0.0, 0.0), two, ROOM)
    assert got[180] == pytest.approx(0.8, abs=1e-12)


def test_noise_is_seeded_and_has_the_asked_spread():
    lidar = LidarModel(Lidar(noise_std_m=0.02))
    room = (-3.0, -3.0, 3.0, 3.0)
    clean = LidarModel(Lidar()).scan((0.0, 0.0, 0.0), Shapes.empty(), room)
    a = lidar.scan((0.0, 0.0, 0.0), Shapes.empty(), room, np.random.default_rng(7))
    b = lidar.scan((0.0, 0.0, 0.0), Shapes.empty(), room, np.random.default_rng(7))
    c = lidar.scan((0.0, 0.0, 0.0), Shapes.empty(), room, np.random.default_rng(8))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    errors = np.concatenate([lidar.scan((0.0, 0.0, 0.0), Shapes.empty(), room, np.random.default_rng(s)) - clean
                             for s in range(50)])
    assert errors.std() == pytest.approx(0.02, rel=0.05)
    assert abs(errors.mean()) < 0.002
    with pytest.raises(ValueError):
        lidar.scan((0.0, 0.0, 0.0), Shapes.empty(), room)


def test_narrow_fov_geometry():
    lidar = LidarModel(Lidar(beams=4, fov_rad=math.pi / 2))
    assert lidar.angles == pytest.approx([-math.pi / 4, -math.pi / 8, 0.0, math.pi / 8])


def test_sim_scan_sees_moving_obstacles_at_the_current_time(scenario_factory):
    sc = scenario_factory(obstacles=[dict(kind="circle", center=(3.0, 1.0), radius_m=0.5, velocity=(0.0, -0.1))],
                          heading=0.0, bounds=(-10, -10, 10, 10))
    sim = Sim(sc)
    sim.advance(10.0)  # the disc is now straight ahead at (3, 0); the robot has not moved
    assert sim.scan()[180] == pytest.approx(2.5, abs=1e-9)
