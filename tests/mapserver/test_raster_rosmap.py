"""rasterize puts shapes where they are; ROS map_server files round-trip; bad files say why."""
import math

import numpy as np
import pytest

from wolfnav.errors import InputError
from wolfnav.mapgrid import Grid
from wolfnav.mapserver.raster import rasterize
from wolfnav.mapserver.rosmap import load_map, parse_yaml, save_map
from wolfnav.world.model import Obstacle, Robot, Scenario


def _scenario(obstacles, bounds=(-1.0, -1.0, 11.0, 11.0)):
    obs = tuple(Obstacle(index=i, **o) for i, o in enumerate(obstacles))
    return Scenario("t", "", bounds, Robot(0.2, (0.0, 0.0), (10.0, 10.0)), obs)


def _occ(grid: Grid, x: float, y: float) -> bool:
    r, c = grid.world_to_cell(np.array([x, y]))
    return bool(grid.data[r, c] == 100)


def test_rasterize_disc_rotated_box_walls_and_moving():
    sc = _scenario([
        dict(kind="circle", center=(3.0, 3.0), radius_m=1.0),
        dict(kind="box", center=(7.0, 7.0), size=(3.0, 0.6), angle_rad=math.pi / 4),
        dict(kind="circle", center=(8.0, 2.0), radius_m=0.5, velocity=(-0.3, 0.0)),
    ])
    g = rasterize(sc, 0.05)
    assert (g.height, g.width) == (240, 240) and g.origin == (-1.0, -1.0) and g.data.dtype == np.int8
    assert _occ(g, 3.0, 3.0) and _occ(g, 3.9, 3.0) and _occ(g, 3.0, 2.1)
    assert not _occ(g, 4.1, 3.0) and not _occ(g, 3.75, 3.75)  # outside the disc (0.75 sqrt 2 > 1)
    area = np.count_nonzero(g.data[1:120, 1:120] == 100) * 0.05 ** 2  # the disc's quadrant of the map
    assert area == pytest.approx(math.pi, rel=0.02)  # a disc: the center rule
    # the box's long axis runs along the diagonal: (7 + 1.2 cos 45, 7 + 1.2 sin 45) is in,
    # the same distance across the axis is out
    d = 1.2 / math.sqrt(2)
    assert _occ(g, 7 + d, 7 + d) and _occ(g, 7 - d, 7 - d)
    assert not _occ(g, 7 + d, 7 - d) and not _occ(g, 7 - d, 7 + d)
    assert not _occ(g, 8.0, 2.0)  # moving obstacles are not on the static map
    assert np.all(g.data[0] == 100) and np.all(g.data[-1] == 100)
    assert np.all(g.data[:, 0] == 100) and np.all(g.data[:, -1] == 100)
    assert np.all(g.data[1:-1, 1:-1][:5, :5] == 0)
    assert set(np.unique(g.data)) == {0, 100}


@pytest.mark.parametrize("angle", [0.0, 0.3, math.pi / 4, 1.1])
def test_every_point_of_a_box_is_in_an_occupied_cell_and_a_door_on_cell_lines_stays_open(angle):
    # a plan that keeps the robot's radius from the occupied cells keeps it from a box only if the
    # cells cover it: the centre rule left boxes' sides and corners up to 3 cm outside
    sc = _scenario([
        dict(kind="box", center=(3.013, 4.021), size=(1.7, 0.23), angle_rad=angle),
        dict(kind="box", center=(2.25, 8.0), size=(4.5, 0.2), angle_rad=0.0),  # a door [4.5, 5.0] at y = 8
        dict(kind="box", center=(7.75, 8.0), size=(5.5, 0.2), angle_rad=0.0),
    ])
    g = rasterize(sc, 0.05)
    rng = np.random.default_rng(3)
    for ob in sc.obstacles:
        u = rng.uniform(-0.5, 0.5, (4000, 2)) * ob.size
        u[:200, 0] = np.sign(u[:200, 0]) * 0.5 * ob.size[0]  # the edges and corners too
        u[200:400, 1] = np.sign(u[200:400, 1]) * 0.5 * ob.size[1]
        c, s_ = math.cos(ob.angle_rad), math.sin(ob.angle_rad)
        pts = ob.center + u @ np.array([[c, s_], [-s_, c]])
        pts = pts[np.all(np.abs((pts - g.origin) / g.resolution_m - np.round((pts - g.origin) / g.resolution_m)) > 1e-6,
                         axis=1)]  # a point on a cell line belongs to two cells: leave those out
        rc = g.world_to_cell(pts)
        assert np.all(g.data[rc[:, 0], rc[:, 1]] == 100), ob
    cols = np.arange(int(round((4.5 + 1.0) / 0.05)), int(round((5.0 + 1.0) / 0.05)))
    row = int(round((8.0 + 1.0) / 0.05))
    assert np.all(g.data[row, cols] == 0) and g.data[row, cols[0] - 1] == 100 and g.data[row, cols[-1] + 1] == 100


def test_rasterize_rejects_bad_resolution():
    with pytest.raises(InputError):
        rasterize(_scenario([]), 0.0)


def test_ros_map_round_trip_with_unknown(tmp_path):
    data = np.zeros((30, 40), dtype=np.int8)
    data[5:10, 20:25] = 100
    data[20:, :3] = -1
    grid = Grid(data, 0.1, (-2.0, 3.5))
    path = save_map(grid, tmp_path / "room.yaml")
    back = load_map(path)
    assert np.array_equal(back.data, grid.data)
    assert back.resolution_m == 0.1 and back.origin == (-2.0, 3.5)
    doc = parse_yaml(path.read_text())
    assert doc["image"] == "room.pgm" and doc["origin"] == [-2.0, 3.5, 0.0] and doc["negate"] == 0
    raw = (tmp_path / "room.pgm").read_bytes()
    assert raw.startswith(b"P5") and raw.endswith(bytes([254]) * 3)  # last image row = map row 0


def test_ros_map_negate_thresholds_and_ascii_pgm(tmp_path):
    # ASCII PGM, 3 x 2, maxval 100; negate: occupancy = v / maxval
    (tmp_path / "m.pgm").write_text("P2\n# comment\n3 2\n100\n0 50 100\n10 90 30\n")
    (tmp_path / "m.yaml").write_text("image: m.pgm  # rel\nresolution: 0.5\norigin: [1.0, 2.0, 0.0]\n"
                                     "negate: 1\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    g = load_map(tmp_path / "m.yaml")
    # image top row (0 50 100) is the map's last row
    assert g.data.tolist() == [[0, 100, -1], [0, -1, 100]]
    assert g.origin == (1.0, 2.0)


@pytest.mark.parametrize("yaml_text, field", [
    ("resolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n", "image"),
    ("image: m.pgm\nresolution: -1\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n", "resolution"),
    ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0.5]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n", "origin"),
    ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 2\nfree_thresh: 0.2\n", "occupied_thresh"),
    ("image: m.bmp\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n", "image"),
])
def test_bad_yaml_names_the_field(tmp_path, yaml_text, field):
    (tmp_path / "m.yaml").write_text(yaml_text)
    with pytest.raises(InputError) as exc:
        load_map(tmp_path / "m.yaml")
    assert exc.value.field == field and exc.value.source.endswith("m.yaml")


def test_bad_image_files(tmp_path):
    yaml = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"
    (tmp_path / "m.yaml").write_text(yaml)
    with pytest.raises(InputError, match="cannot read image"):
        load_map(tmp_path / "m.yaml")  # missing
    (tmp_path / "m.pgm").write_bytes(b"P5\n4 4\n255\n" + bytes(5))
    with pytest.raises(InputError, match="too short"):
        load_map(tmp_path / "m.yaml")
    (tmp_path / "m.pgm").write_bytes(b"P6\n4 4\n255\n" + bytes(48))
    with pytest.raises(InputError, match="not a PGM"):
        load_map(tmp_path / "m.yaml")
    with pytest.raises(InputError, match="cannot read map"):
        load_map(tmp_path / "absent.yaml")
