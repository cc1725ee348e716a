"""Inputs that used to end in a traceback where one line and exit 2 are promised (issue 18 item 5):
a PGM with no data, a P2 PGM with a non-number, bounds of ±1e6 m (a 1.4 PiB grid), a binary file
given as a scenario."""
from __future__ import annotations

import subprocess

import pytest

from wolfnav.errors import InputError
from wolfnav.mapserver.raster import rasterize
from wolfnav.mapserver.rosmap import load_map
from wolfnav.world.scenario import load_scenario, scenario_path
from tests.procs import REPO, wolfnav_cmd

YAML = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"


def one_line(*args: str) -> str:
    """Run `wolfnav ARGS`, expect exit 2 and one line on stderr; that line."""
    r = subprocess.run(wolfnav_cmd(*args), cwd=REPO, capture_output=True, text=True, timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "Traceback" not in r.stderr, r.stderr[-2000:]
    return lines[0]


@pytest.mark.parametrize("pgm, why", [
    (b"P5\n4 4\n255", "too short"),  # the header and nothing after it
    (b"P2\n2 2\n255\n1 2 x 4\n", "pixel 2: b'x' is not a whole number"),
    (b"P2\n2 2\n255\n1 2 3 -4\n", "pixel 3"),
    (b"P2\n2 2\n255\n1 2 3 999\n", "above maxval 255"),
])
def test_bad_pgm_data_is_an_input_error(tmp_path, pgm, why):
    (tmp_path / "m.yaml").write_text(YAML)
    (tmp_path / "m.pgm").write_bytes(pgm)
    with pytest.raises(InputError, match=why) as exc:
        load_map(tmp_path / "m.yaml")
    assert exc.value.source.endswith("m.pgm")


def test_mapserver_on_a_pgm_without_data_says_so_in_one_line(tmp_path):
    (tmp_path / "m.yaml").write_text(YAML)
    (tmp_path / "m.pgm").write_bytes(b"P5\n4 4\n255")
    assert "m.pgm" in one_line("mapserver", "--map", str(tmp_path / "m.yaml"))


def huge(tmp_path):
    text = scenario_path("paper-s1").read_text()
    lines = [("bounds = [-1e6, -1e6, 1e6, 1e6]" if ln.startswith("bounds") else ln) for ln in text.splitlines()]
    path = tmp_path / "huge.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_grid_too_large_is_refused_before_it_is_allocated(tmp_path):
    with pytest.raises(InputError, match="cells a map may have") as exc:
        rasterize(load_scenario(huge(tmp_path)))
    assert exc.value.field == "world.bounds"
    line = one_line("plan", str(huge(tmp_path)))
    assert "huge.toml" in line and "world.bounds" in line


def test_a_binary_file_as_scenario_is_an_input_error(tmp_path):
    path = tmp_path / "blob.toml"
    path.write_bytes(bytes(range(128, 256)) * 8)
    with pytest.raises(InputError, match="not a TOML text file"):
        load_scenario(path)
    assert str(path) in one_line("plan", str(path))
