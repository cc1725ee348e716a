"""The map server: handler values without zenoh; the process publishes a latched map late joiners get."""
from __future__ import annotations

import os
import queue
import signal

import numpy as np
import pytest

from wolfnav.schemas import messages as m
from wolfnav.errors import InputError
from wolfnav.mapserver.handler import load_grid, map_messages
from wolfnav.mapserver.raster import rasterize
from wolfnav.mapserver.rosmap import save_map
from wolfnav.world.scenario import load_scenario
from tests.procs import kill, spawn

BOXED = """
name = "boxed"
[world]
bounds = [-1.0, -1.0, 4.0, 2.0]
[robot]
radius = 0.2
start = [0.0, 0.0]
goal = [3.0, 0.0]
[[obstacle]]
type = "box"
center = [1.5, 1.0]
size = [0.6, 0.4]
[[obstacle]]
type = "circle"
center = [2.5, -0.5]
radius = 0.3
velocity = [0.0, 0.1]
"""


@pytest.fixture
def boxed(tmp_path):
    path = tmp_path / "boxed.toml"
    path.write_text(BOXED)
    return str(path)


def occupied_at(grid_msg, x, y) -> int:
    data, res, (ox, oy) = m.grid_arrays(grid_msg)
    return int(data[int((y - oy) // res), int((x - ox) // res)])


def test_map_message_carries_the_rasterized_static_obstacles(boxed):
    grid = load_grid(boxed, None, 0.1)
    out = map_messages(grid, source=boxed)
    assert [k for k, _ in out] == ["map", "rosout"]
    msg = out[0][1]
    assert msg.header.frame_id == "odom" and m.to_sec(msg.header.stamp) == 0.0
    assert (msg.info.width, msg.info.height) == (50, 30) and msg.info.resolution == pytest.approx(0.1)
    assert (msg.info.origin.position.x, msg.info.origin.position.y) == (-1.0, -1.0)
    assert occupied_at(msg, 1.5, 1.0) == 100  # the box's center
    assert occupied_at(msg, 2.5, -0.5) == 0  # a moving disc is not on the map
    assert occupied_at(msg, 0.0, 0.0) == 0 and occupied_at(msg, -0.95, 0.0) == 100  # free start, wall
    np.testing.assert_array_equal(m.grid_arrays(msg)[0], rasterize(load_scenario(boxed), 0.1).data)
    assert "50 x 30" in out[1][1].msg and boxed in out[1][1].msg


def test_load_grid_sources_and_errors(boxed, tmp_path):
    assert load_grid().data.shape == (240, 240)  # the default scenario, paper-s2, at 0.05 m
    yaml = save_map(load_grid(boxed, None, 0.1), tmp_path / "site.yaml")
    grid = load_grid(None, str(yaml))
    assert grid.resolution_m == pytest.approx(0.1) and grid.data.shape == (30, 50)
    with pytest.raises(InputError, match="not both"):
        load_grid(boxed, str(yaml))
    with pytest.raises(InputError, match="resolution"):
        load_grid(boxed, None, 0.0)


@pytest.mark.process
def test_late_joiner_gets_the_latched_map(router, bus, boxed):
    proc = spawn(["mapserver", boxed, "--resolution", "0.1"], router)
    try:
        first = bus("planner")
        got: "queue.Queue" = queue.Queue()
        first.subscribe("map", lambda ev: got.put(ev.msg))
        assert not first.wait_for(["mapserver"], timeout_s=15)
        got.get(timeout=10)  # published by now; whoever joins next is late
        late = bus("viz")
        late_got: "queue.Queue" = queue.Queue()
        late.subscribe("map", lambda ev: late_got.put(ev.msg))
        msg = late_got.get(timeout=10)
        assert (msg.info.width, msg.info.height) == (50, 30) and msg.info.resolution == pytest.approx(0.1)
        assert occupied_at(msg, 1.5, 1.0) == 100 and occupied_at(msg, 0.0, 0.0) == 0
        os.killpg(proc.pid, signal.SIGTERM)  # SIGTERM as well as SIGINT (stop) ends it cleanly
        assert proc.wait(10) == 0
    finally:
        kill(proc)


@pytest.mark.process
@pytest.mark.parametrize("args, names", [
    (["no-such-scenario"], "no-such-scenario"),
    (["--map", "missing.yaml"], "missing.yaml"),
])
def test_bad_input_exits_2_with_one_line(args, names):
    proc = spawn(["mapserver", *args])
    _, err = proc.communicate(timeout=30)
    lines = err.decode().strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and names in lines[0]
    assert lines[0].startswith("wolfnav mapserver: error:")
