"""Parameters files (docs/interfaces.md §8): dump and load round-trip, each bad value or key is one
exit-2 line naming the field path, and the services take what a file says."""
from __future__ import annotations

import argparse

import pytest

from wolfnav import params
from wolfnav.cli import main
from wolfnav.errors import InputError
from wolfnav.params_cli import resolve


def _run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def _write(tmp_path, text: str, name="p.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_dump_load_dump_gives_the_same_bytes(tmp_path, capsys):
    code, first, _ = _run(["params", "dump"], capsys)
    assert code == 0
    path = _write(tmp_path, first)
    code, second, _ = _run(["params", "dump", "--params", path], capsys)
    assert code == 0 and second == first
    for section in params.SECTIONS:
        assert f"\n{section}:\n  ros__parameters:\n" in first
    import yaml  # a YAML 1.1 reader, as ROS 2's parameter parser is, reads the same values
    from ruamel.yaml import YAML

    assert yaml.safe_load(first) == YAML(typ="safe", pure=True).load(first)


def test_dump_carries_units_and_the_papers_sources(capsys):
    _, out, _ = _run(["params", "dump"], capsys)
    assert "max_accel_mps2: 0.2  # [m/s²] va of (21) and (28), Table 4" in out
    assert "heading_weight: 1.0  # α of (25) and (33), Head" in out
    assert "s_max: 10.0  # Smax of (8), Table 2" in out
    assert "control_period_s: 0.1  # [s] Δt of (21) and (23), Table 4" in out


def test_dump_of_one_service_is_that_section_only(capsys):
    code, out, _ = _run(["params", "dump", "planner"], capsys)
    assert code == 0
    assert "planner:\n  ros__parameters:\n" in out and "controller:" not in out
    assert "robot_radius_m" not in out  # the robot section gives it


def test_a_changed_value_is_kept_and_the_rest_stay_defaults(tmp_path, capsys):
    path = _write(tmp_path, "controller:\n  ros__parameters:\n    heading_weight: 2\n"
                            "    tracking:\n      gate_m: 0.5\n")
    table = resolve(path)
    cfg = table["controller"][0]
    assert cfg.heading_weight == 2.0 and isinstance(cfg.heading_weight, float)
    assert cfg.tracking.gate_m == 0.5 and cfg.tracking.join_m == 0.15
    assert cfg.clearance_weight == 0.8


@pytest.mark.parametrize("body, field, reason", [
    ("controller:\n  ros__parameters:\n    heading_weight: x\n",
     "controller.ros__parameters.heading_weight", "expected a number, got 'x'"),
    ("controller:\n  ros__parameters:\n    tracking:\n      min_points: 2.5\n",
     "controller.ros__parameters.tracking.min_points", "expected an integer, got 2.5"),
    ("controller:\n  ros__parameters:\n    adaptive_speed: 1\n",
     "controller.ros__parameters.adaptive_speed", "expected true or false, got 1"),
    ("controller:\n  ros__parameters:\n    heading_wieght: 1.0\n",
     "controller.ros__parameters.heading_wieght", "unknown key"),
    ("controller:\n  ros__parameters:\n    robot_radius_m: 0.3\n",  # the robot section's, not this one's
     "controller.ros__parameters.robot_radius_m", "unknown key"),
    ("contoller:\n  ros__parameters: {}\n", "contoller", "unknown section"),
    ("planner:\n  heading_weight: 1\n", "planner", "ros__parameters"),
    ("planner:\n  ros__parameters:\n    population: 2\n", "planner.ros__parameters.population", "at least 4"),
    ("planner:\n  ros__parameters:\n    gsgwo:\n      mutation: gaussian\n",
     "planner.ros__parameters.gsgwo.mutation", "must be one of uniform, local, pack"),
    ("controller:\n  ros__parameters:\n    xi_min: 0.9\n",  # the dataclass's own check
     "controller.ros__parameters.xi_min", "must not exceed speed_weight"),
    ("controller:\n  ros__parameters:\n    tracking:\n      join_m: -1\n",
     "controller.ros__parameters.tracking.join_m", "must not be negative"),
    ("robot:\n  ros__parameters:\n    lidar_pose: [0.1, 0.0, 0.0]\n",
     "robot.ros__parameters.lidar_pose", "not supported yet"),
    ("robot:\n  ros__parameters:\n    limits:\n      max_speed_mps: .nan\n",
     "robot.ros__parameters.limits.max_speed_mps", "expected a finite number"),
])
def test_a_bad_file_exits_2_with_one_line_naming_the_field_path(tmp_path, capsys, body, field, reason):
    path = _write(tmp_path, body)
    code, out, err = _run(["params", "dump", "--params", path], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and out == "" and len(lines) == 1, err
    assert lines[0].startswith(f"wolfnav params: error: {path}: {field}: "), lines[0]
    assert reason in lines[0]


def test_not_yaml_and_a_missing_file_are_exit_2(tmp_path, capsys):
    path = _write(tmp_path, "controller: [unclosed\n")
    code, _, err = _run(["params", "dump", "--params", path], capsys)
    assert code == 2 and "not YAML" in err and len(err.strip().splitlines()) == 1
    code, _, err = _run(["params", "dump", "--params", str(tmp_path / "none.yaml")], capsys)
    assert code == 2 and "cannot read" in err


def test_the_scenario_gives_the_robot_and_the_file_goes_over_it(tmp_path):
    path = _write(tmp_path, "robot:\n  ros__parameters:\n    goal_tolerance_m: 0.4\n")
    robot = resolve(path, "paper-s1")["robot"][0]
    assert robot.goal_tolerance_m == 0.4 and robot.radius_m == 0.2  # paper-s1's radius, the file's tolerance


def _controller_args(**kw):
    from wolfnav.controller.node import add_arguments

    p = argparse.ArgumentParser()
    add_arguments(p)
    return p.parse_args([f"--{k.replace('_', '-')}={v}" for k, v in kw.items()])


def test_the_controller_takes_robot_and_controller_sections_and_options_win(tmp_path, monkeypatch):
    from wolfnav.controller.node import make_config

    monkeypatch.delenv(params.ENV, raising=False)
    path = _write(tmp_path, "robot:\n  ros__parameters:\n    radius_m: 0.3\n    limits:\n      max_speed_mps: 0.5\n"
                            "controller:\n  ros__parameters:\n    path_weight: 0.5\n")
    cfg = make_config(_controller_args(params=path))
    assert (cfg.robot_radius_m, cfg.limits.max_speed_mps, cfg.path_weight) == (0.3, 0.5, 0.5)
    cfg = make_config(_controller_args(params=path, robot_radius=0.25))
    assert cfg.robot_radius_m == 0.25
    monkeypatch.setenv(params.ENV, path)  # what `wolfnav run` hands its services
    assert make_config(_controller_args()).path_weight == 0.5


def test_without_a_file_the_services_configs_are_the_code_defaults(monkeypatch):
    from wolfnav.controller.config import ControllerConfig
    from wolfnav.controller.node import make_config
    from wolfnav.planner.core import PlannerConfig
    from wolfnav.planner.node import add_arguments, make_handler

    monkeypatch.delenv(params.ENV, raising=False)
    assert make_config(_controller_args()) == ControllerConfig()
    p = argparse.ArgumentParser()
    add_arguments(p)
    assert make_handler(p.parse_args([])).planner.config == PlannerConfig()


def test_the_planner_takes_its_section_and_the_gsgwo_constants(tmp_path, monkeypatch):
    from wolfnav.planner.node import add_arguments, make_handler

    monkeypatch.delenv(params.ENV, raising=False)
    path = _write(tmp_path, "robot:\n  ros__parameters:\n    radius_m: 0.25\n"
                            "planner:\n  ros__parameters:\n    iterations: 60\n    gsgwo:\n      s_max: 20\n")
    p = argparse.ArgumentParser()
    add_arguments(p)
    planner = make_handler(p.parse_args(["--params", path, "--waypoints", "4"])).planner
    cfg = planner.config
    assert (cfg.iterations, cfg.waypoints, cfg.robot_radius_m, cfg.gsgwo.s_max) == (60, 4, 0.25, 20.0)
    assert cfg.optimizer_config("gsgwo").s_max == 20.0
    assert cfg.optimizer_config("gsgwo-paper") is None  # the paper's fixed reference keeps Table 2


def test_a_value_that_needs_a_dot_for_yaml_1_1_readers_gets_one():
    assert params._scalar(1e-05) == "1.0e-05" and params._scalar(0.05) == "0.05"
    import yaml  # PyYAML reads YAML 1.1, as ROS 2's parameter parser does

    assert yaml.safe_load(params._scalar(1e-05)) == 1e-05


def test_an_input_error_from_an_unknown_type_is_not_the_users(tmp_path):
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Odd:
        x: complex = 1j

    with pytest.raises(TypeError):
        params.overlay(Odd(), {"x": 1}, "odd")
    with pytest.raises(InputError):
        params.overlay(Odd(), {"y": 1}, "odd")


def test_run_with_a_bad_parameters_file_exits_2_before_starting_anything(tmp_path):
    import subprocess

    from tests.procs import REPO, wolfnav_cmd

    path = _write(tmp_path, "planner:\n  ros__parameters:\n    iterations: many\n")
    out = subprocess.run(wolfnav_cmd("run", "paper-s1", "--rate", "0", "--params", path, "--record",
                                     str(tmp_path / "r.mcap")), cwd=REPO, capture_output=True, text=True, timeout=120)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1, out.stderr
    assert lines[0] == (f"wolfnav run: error: {path}: planner.ros__parameters.iterations: "
                        "expected an integer, got 'many'")
    assert not (tmp_path / "r.services").exists()  # no service was started, no log written
