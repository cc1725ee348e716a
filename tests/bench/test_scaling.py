"""`wolfnav bench scaling --quick`: the reduced form of the scaling study (issue 19's figures)."""
import argparse
import json

import pytest

from wolfnav.bench import scaling
from wolfnav.errors import InputError


def _args(*argv):
    p = argparse.ArgumentParser()
    scaling.add_arguments(p)
    return p.parse_args([str(a) for a in argv])


def test_quick_scaling_writes_every_in_process_series_and_its_figures(tmp_path, capsys):
    assert scaling.main(_args("--quick", "--only", "plan,control,sim", "--out", tmp_path)) == 0
    (doc_path,) = tmp_path.glob("scaling-*.json")
    doc = json.loads(doc_path.read_text())
    assert [s["side_m"] for s in doc["plan"]["by_side"]] == [12.0, 20.0]
    assert [s["obstacles"] for s in doc["plan"]["by_count"]] == [10, 40]
    for s in doc["plan"]["by_side"] + doc["plan"]["by_count"]:
        assert s["feasible"] == "2/2" and 0.98 < s["length_ratio_mean"] < 1.1 and s["cpu_ms_p99"] >= s["cpu_ms_median"] > 0
    assert [s["beams"] for s in doc["control"]["beams"]] == [360, 720]
    assert [s["movers"] for s in doc["control"]["movers"]] == [0, 3]
    assert doc["control"]["movers"][0]["tracked_mean"] == 0 < doc["control"]["movers"][1]["tracked_mean"]
    assert all(s["wall_ms_p99"] >= s["wall_ms_median"] > 0 for s in doc["control"]["beams"])
    assert [s["obstacles"] for s in doc["sim"]] == [20, 60] and all(s["real_time_factor"] > 1 for s in doc["sim"])
    for kind in ("plan", "control", "sim"):
        assert doc_path.with_name(doc_path.stem + f"-{kind}.png").stat().st_size > 10_000
    assert "written" in capsys.readouterr().out


def test_an_unknown_figure_is_refused_by_name():
    with pytest.raises(InputError, match="bogus"):
        scaling.main(_args("--only", "bogus", "--quick"))


@pytest.mark.process
def test_quick_scaling_of_the_services_as_processes(tmp_path, capsys):
    """recorder, robots and lockstep: every message recorded at 100 B and at 1 MB, a robot of the
    generated graph file answering its scans in its own recording, a whole lockstep run driving
    (two namespaced robots on one router: tests/launcher/test_graph_run.py)."""
    assert scaling.main(_args("--quick", "--only", "recorder,robots,lockstep", "--out", tmp_path)) == 0
    (doc_path,) = tmp_path.glob("scaling-*.json")
    doc = json.loads(doc_path.read_text())
    rec = doc["recorder"]
    assert [r["bytes"] // 100 for r in rec] == [1, 10000] and all(r["lost"] == 0 and r["msg_per_s"] > 0 for r in rec)
    (one,) = doc["robots"]
    assert one["robots"] == 1 and one["recordings"] == 1 and one["error"] == ""
    assert one["scans_answered"] > 10 and one["latency_ms_p99"] >= one["latency_ms_median"] > 0
    (run,) = doc["lockstep"]
    assert run["obstacles"] == 10 and run["sim_s"] > 2 and run["real_time_factor"] > 0
    for kind in ("recorder", "robots", "lockstep"):
        assert doc_path.with_name(doc_path.stem + f"-{kind}.png").stat().st_size > 10_000
