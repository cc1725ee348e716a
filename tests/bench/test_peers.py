"""The peers of `wolfnav bench perf` (the optional `peers` extra): each adapter, when its peer is
importable, gives a feasible path / a command / a matching scan on a tiny world; without the peers
the bench names each skipped peer in one line and still succeeds."""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import pytest

from wolfnav.bench import peers
from wolfnav.world.model import Obstacle, Robot, Scenario


def tiny() -> Scenario:
    """4 m x 4 m, one disc across the straight line: every planner must go round it."""
    return Scenario(name="tiny", description="", bounds=(0.0, 0.0, 4.0, 4.0),
                    robot=Robot(radius_m=0.2, start=(0.5, 0.5), goal=(3.5, 3.5)),
                    obstacles=(Obstacle(index=0, kind="circle", center=(2.0, 2.0), radius_m=0.6),))


@pytest.fixture(scope="module")
def tiny_map():
    from wolfnav.bench.perf_peers_plan import Map

    return Map(tiny(), 6.0)


def test_ompl_bitstar_finds_a_feasible_path_the_bench_accepts(tiny_map):
    ompl = pytest.importorskip("ompl")
    from wolfnav.bench.perf_peers_plan import plan_ompl

    ok, length = tiny_map.judge(plan_ompl(ompl, tiny_map, "BITstar", 0.05, seed=0))
    assert ok and length >= tiny_map.shortest_m - 1e-9


def test_pyastar2d_finds_a_feasible_path_the_bench_accepts(tiny_map):
    pyastar2d = pytest.importorskip("pyastar2d")
    from wolfnav.bench.perf_peers_plan import plan_astar

    ok, length = tiny_map.judge(plan_astar(pyastar2d, tiny_map))
    assert ok and length >= tiny_map.shortest_m - 1e-9


def test_the_judge_rejects_a_path_through_the_disc(tiny_map):
    assert tiny_map.judge([(0.5, 0.5), (3.5, 3.5)])[0] is False
    assert tiny_map.judge([])[0] is False


def test_c_dwa_samples_wolfnavs_pairs_and_returns_a_command_within_limits():
    dwa = pytest.importorskip("dwa")
    from wolfnav.bench.perf_peers_control import c_steps, c_window, evaluated_steps
    from wolfnav.controller import ControllerConfig

    cfg = ControllerConfig()
    c_cfg = c_window(dwa, cfg, 0.5, 0.1, cfg.robot_radius_m)
    window = dwa.DynamicWindow((0.5, 0.1), c_cfg)
    assert (len(window.possible_v), len(window.possible_w)) == (cfg.v_samples, cfg.w_samples)
    wall = np.array([(1.0, y) for y in np.linspace(-1.0, 1.0, 41)], dtype=np.float32)
    v, w = dwa.planning((0.0, 0.0, 0.0), (0.5, 0.1), (3.0, 0.0), wall, c_cfg)
    assert cfg.limits.min_speed_mps <= v <= cfg.limits.max_speed_mps + 1e-6
    steps = c_steps(cfg.control_period_s, cfg.horizon_s)
    done = evaluated_steps((0.0, 0.0, 0.0), window.possible_v, window.possible_w, wall, cfg.control_period_s,
                           steps, cfg.robot_radius_m)
    # the wall 1 m ahead stops the fast straight pairs early: fewer steps than all of them
    assert 0 < done < cfg.v_samples * cfg.w_samples * steps


def test_irsim_sees_the_same_world_as_wolfnavs_lidar():
    irsim = pytest.importorskip("irsim")
    from wolfnav.bench.perf_peers_sim import irsim_yaml
    from wolfnav.sim2d.world import Sim

    s = tiny()
    ours = Sim(s, seed=0).scan()
    path = Path(tempfile.mkdtemp()) / "tiny.yaml"
    path.write_text(irsim_yaml(s, 360, 8.0))
    env = irsim.make(str(path), display=False, headless=True, log_level="ERROR")
    env.robot.lidar.step(env.robot.state)
    theirs = np.where(env.robot.lidar.valid, env.robot.lidar.range_data, np.inf)
    ahead = slice(170, 191)  # straight at the disc: 2.12 m to its centre less 0.6
    assert np.allclose(theirs[ahead], ours[ahead], atol=0.05)


def test_bench_without_peers_prints_one_skip_line_each_and_succeeds(monkeypatch, capsys, tmp_path):
    from wolfnav.bench import perf

    real = peers.importlib.import_module
    names = {name for name, _ in peers.PEERS.values()}

    def no_peers(name, *a, **kw):
        if name in names:
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return real(name, *a, **kw)

    monkeypatch.setattr(peers.importlib, "import_module", no_peers)
    from wolfnav.bench import perf_peers_plan

    # wolfnav's own rows still run: on the tiny map (plan), for 10 sim s (sim)
    monkeypatch.setattr(perf_peers_plan, "maps", lambda quick: [perf_peers_plan.Map(tiny(), 6.0)])
    args = argparse.Namespace(quick=True, only=["peers_control", "peers_plan", "peers_sim"], out=str(tmp_path))
    assert perf.main(args) == 0
    out = capsys.readouterr().out
    lines = [line for line in out.splitlines() if line.startswith("peer ") and " skipped: " in line]
    assert sorted(line.split()[1] for line in lines) == sorted(peers.PEERS)
    assert all("install:" in line for line in lines)
    assert "plan wolfnav gsgwo" in out and "wolfnav real-time factor" in out  # wolfnav's own rows still run
