"""The `sim` perf part answers with well-formed rows (timings are reported, never asserted)."""
from __future__ import annotations

import math

from wolfnav.bench import perf_sim


def test_perf_sim_rows():
    rows = perf_sim.measure(quick=True)
    metrics = [r["metric"] for r in rows]
    assert any(m.startswith("scan 360 beams, 20 obstacles") for m in metrics)
    assert any(m.startswith("real-time factor") for m in metrics)
    for r in rows:
        assert "part" not in r and r["unit"]
        assert set(r) <= {"metric", "median", "p99", "value", "unit", "target", "note"}
        assert all(math.isfinite(r[k]) and r[k] > 0 for k in ("median", "p99", "value") if k in r)


def test_bench_world_has_twenty_obstacles_of_both_kinds_some_moving():
    sc = perf_sim.twenty_obstacles()
    assert len(sc.obstacles) == 20
    assert {o.kind for o in sc.obstacles} == {"circle", "box"}
    assert 0 < len(sc.moving_obstacles) < 20
