"""`wolfnav bench dynamic` in reduced size, and perf part `e2e` quick: real processes, finite numbers."""
from __future__ import annotations

import argparse
import json
import math
import tomllib

import pytest

from wolfnav.bench import dynamic, perf_e2e


def _args(**kw) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    dynamic.add_arguments(p)
    return p.parse_args([f"--{k.replace('_', '-')}={v}" for k, v in kw.items()])


def test_static_baseline_is_paper_s2_without_its_movers():
    from wolfnav.world.scenario import load_scenario, parse_scenario

    static = parse_scenario(tomllib.loads(dynamic.static_toml()))
    s2 = load_scenario("paper-s2")
    assert static.name == dynamic.STATIC_NAME
    assert static.obstacles == tuple(o for o in s2.obstacles if not o.moving)
    assert static.robot == s2.robot and static.bounds == s2.bounds


def test_summarise_counts_only_successes_for_length_and_time():
    runs = [{"reached": True, "collisions": 0, "path_length_m": 14.0, "time_s": 20.0, "min_clearance_m": 0.1},
            {"reached": False, "collisions": 1, "path_length_m": 3.0, "time_s": 5.0, "min_clearance_m": -0.02},
            {"reached": True, "collisions": 0, "path_length_m": 16.0, "time_s": 30.0, "min_clearance_m": 0.3}]
    s = dynamic.summarise(runs)
    assert s["success"] == pytest.approx(2 / 3) and s["collided"] == pytest.approx(1 / 3)
    assert s["path_m"] == 15.0 and s["time_s"] == 25.0
    assert s["min_clear_m"] == -0.02 and s["mean_clear_m"] == pytest.approx(0.38 / 3)
    assert dynamic.summarise([runs[1]])["path_m"] is None
    broken = dynamic.summarise(runs + [{"reached": False, "collisions": 0, "error": "no summary (exit 1)"}])
    assert broken["errors"] == 1 and broken["runs"] == 3 and broken["success"] == s["success"]


def test_bad_counts_and_methods_are_input_errors():
    from wolfnav.errors import InputError

    for text in ("7", "-1", "a,b", ""):
        with pytest.raises(InputError):
            dynamic.parse_counts(text)
    with pytest.raises(InputError):
        dynamic.parse_methods("dwa,vfh")
    assert dynamic.parse_counts("3,1,3") == [1, 3]


QUICK_METHODS = ("dwa", "fusion")  # one round of the two jobs; the other methods are flags on these


def test_every_default_method_is_a_known_one():
    assert set(dynamic.DEFAULT_METHODS) <= set(dynamic.METHODS)
    assert dynamic.parse_methods(",".join(dynamic.DEFAULT_METHODS)) == list(dynamic.DEFAULT_METHODS)


@pytest.mark.process
def test_suite_one_seed_one_count(tmp_path):
    assert dynamic.main(_args(seeds=1, counts="1", out=tmp_path, timeout=60, methods=",".join(QUICK_METHODS))) == 0
    (out,) = tmp_path.glob("dynamic-*.json")
    doc = json.loads(out.read_text())
    assert doc["suite"] == "dynamic" and doc["counts"] == [1] and doc["seeds"] == 1
    assert {r["method"] for r in doc["rows"]} == set(QUICK_METHODS)
    assert len(doc["runs"]) == len(QUICK_METHODS)
    for row in doc["rows"]:
        assert 0.0 <= row["success"] <= 1.0 and 0.0 <= row["collided"] <= 1.0
        for key in ("path_m", "path_std_m", "time_s", "min_clear_m", "mean_clear_m"):
            assert row[key] is None or math.isfinite(row[key]), (row["method"], key)
        assert (row["path_m"] is None) == (row["success"] == 0.0)
    for run in doc["runs"]:
        assert "error" not in run and run["exit_code"] in (0, 1)
    stem = out.stem
    for png in [f"{stem}-fig10.png"] + [f"{stem}-fig9-{m}.png" for m in QUICK_METHODS]:
        assert (tmp_path / png).stat().st_size > 1000, png
    assert list((tmp_path).glob("dynamic-*/*.mcap")), "recordings kept"


@pytest.mark.process
def test_perf_e2e_quick_rows_are_finite():
    rows = perf_e2e.measure(quick=True)
    assert {r["unit"] for r in rows} == {"x", "ms"}
    for row in rows:
        numbers = [row[k] for k in ("median", "p99", "value") if k in row]
        assert numbers and all(v is not None and math.isfinite(v) and v > 0 for v in numbers), row
    latency = next(r for r in rows if r["unit"] == "ms")
    assert latency["median"] <= latency["p99"]
