"""The process graph as data (launcher/graph.py): the shipped default graph fills in to exactly the
argument lists the launcher used to build in code, variables splice and vanish as documented, and a
bad graph file is one InputError naming file and field."""
import argparse

import pytest

from wolfnav.errors import InputError
from wolfnav.launcher import cli
from wolfnav.launcher.graph import load_graph, resolve_graph, shipped_graphs
from wolfnav.world.scenario import load_scenario, resolve


def run_args(*argv):
    p = argparse.ArgumentParser()
    cli.add_arguments(p)
    return p.parse_args(list(argv))


def argvs(args, record="/r/x.mcap", viz_file=None, graph=None):
    scenario = load_scenario(args.scenario)
    ref = str(resolve(args.scenario))
    robots, nodes = load_graph(resolve_graph(graph)).instantiate(
        cli.graph_variables(args, scenario, ref, record, viz_file))
    return ref, robots, {n.name: n.argv() for n in nodes}, nodes


def test_default_graph_gives_the_argument_lists_the_launcher_built_in_code():
    # The lists below are what launcher/cli.py's _services wrote before the graph was data
    # (commit a213d28, and main's --continue-on-collision and --hold-for for the sim since): same
    # argv, same order, so a lockstep run is byte-identical.
    ref, robots, got, nodes = argvs(run_args("paper-s1", "--rate", "0", "--seed", "3", "--planner", "pso",
                                             "--no-path-offset", "--predict-motion"))
    assert [n.name for n in nodes] == ["recorder", "mapserver", "planner", "controller", "sim"]
    assert got == {
        "recorder": ["recorder", "-o", "/r/x.mcap", "--meta", f"scenario={ref}", "--meta", "planner=pso",
                     "--meta", "controller=idwa", "--meta", "seed=3", "--meta", "rate=0",
                     "--meta", "robot_radius_m=0.2", "--meta", "goal_tolerance_m=0.25"],
        "mapserver": ["mapserver", ref],
        "planner": ["planner", "--planner", "pso", "--seed", "3", "--scenario", ref, "--lockstep"],
        "controller": ["controller", "--controller", "idwa", "--scenario", ref, "--lockstep",
                       "--no-path-offset", "--predict-motion"],
        "sim": ["sim", ref, "--rate", "0", "--seed", "3", "--hold-for", "recorder,controller"],
    }
    by = {n.name: n for n in nodes}
    assert by["sim"].start == "after_goal" and by["sim"].restart == "never"
    assert by["recorder"].stop == "last" and by["recorder"].output == "/r/x.mcap"
    assert [(r.namespace, r.scenario) for r in robots] == [("", ref)]


def test_real_time_without_recording_with_headless_viz():
    ref, _, got, nodes = argvs(run_args("paper-s2", "--viz", "--namespace", "bot", "--continue-on-collision"),
                               record=None, viz_file="/r/v.rrd")
    assert "recorder" not in got
    assert got["planner"] == ["planner", "--planner", "gsgwo", "--seed", "0", "--scenario", ref]
    assert got["viz"] == ["viz", "--robot-radius", "0.2", "-o", "/r/v.rrd"]
    assert got["sim"] == ["sim", ref, "--rate", "1", "--seed", "0", "--continue-on-collision"]
    assert {n.namespace for n in nodes} == {"bot"}


def test_a_restarted_writer_writes_the_next_part_of_its_declared_output():
    *_, nodes = argvs(run_args("paper-s1"))
    rec = next(n for n in nodes if n.name == "recorder")
    part = cli.next_part(rec.output, 0)
    assert part == "/r/x.part1.mcap"
    restarted = rec.argv(output=part)
    assert restarted[:3] == ["recorder", "-o", "/r/x.part1.mcap"] and restarted[3:] == rec.argv()[3:]


def test_run_offers_every_planner_that_plan_offers():
    from wolfnav.planner import plan_cli
    def choices(add):
        p = argparse.ArgumentParser()
        add(p)
        return next(a.choices for a in p._actions if "--planner" in a.option_strings)
    assert choices(cli.add_arguments) == choices(plan_cli.add_arguments)


def test_shipped_graphs_load():
    assert {"default", "two-robots"} <= set(shipped_graphs())
    for path in shipped_graphs().values():
        load_graph(path)


@pytest.mark.parametrize("text, field", [
    ('[[node]]\nname = "a"\ncommand = "nope"\n', "node[0].command"),
    ('[[node]]\nname = "a"\ncommand = "sim"\nrestart = "always"\n', "node[0].restart"),
    ('[[node]]\nname = "a"\ncommand = "sim"\nargs = "x"\n', "node[0].args"),
    ('[[node]]\nname = "a"\ncommand = "sim"\ncolour = 1\n', "node[0]"),
    ('[[node]]\nname = "a"\ncommand = "sim"\n[[node]]\nname = "a"\ncommand = "planner"\n', "node[1].name"),
    ('[graph]\nname = "empty"\n', "node"),
    ('[[node\n', ""),
])
def test_bad_graph_files_are_one_input_error(tmp_path, text, field):
    path = tmp_path / "g.toml"
    path.write_text(text)
    with pytest.raises(InputError) as exc:
        load_graph(path)
    assert str(path) in str(exc.value) and field in str(exc.value)


@pytest.mark.parametrize("args", [
    '["paper-s1", "--ros-discovery", "rmw_zenoh"]', '["--ros-discovery=off"]', '["--ros-disc", "bridge"]'])
def test_ros_discovery_in_a_nodes_args_is_refused_in_one_line(tmp_path, args):
    # One mode per run (docs/graph.md): a node of its own mode would speak to the others on other keys.
    path = tmp_path / "g.toml"
    path.write_text(f'[[node]]\nname = "sim"\ncommand = "sim"\nargs = {args}\n')
    with pytest.raises(InputError) as exc:
        load_graph(path)
    i = 1 if "paper-s1" in args else 0
    assert str(exc.value).startswith(f"{path}: node[0].args[{i}]: --ros-discovery is one setting for the whole run")
    assert "`wolfnav run --ros-discovery`" in str(exc.value) and "\n" not in str(exc.value)


def test_options_that_only_look_like_ros_discovery_pass(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text('[[node]]\nname = "planner"\ncommand = "planner"\nargs = ["--ro", "0.3", "--meta", "x=--ros-discovery"]\n')
    load_graph(path)


def test_unknown_variable_is_named_before_anything_starts(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text('[[node]]\nname = "sim"\ncommand = "sim"\nargs = ["${scenari}"]\n')
    with pytest.raises(InputError, match=r"node sim: args\[0\].*\$\{scenari\}"):
        argvs(run_args("paper-s1"), graph=str(path))


def test_missing_graph_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="--graph"):
        load_graph(tmp_path / "none.toml")
    with pytest.raises(InputError, match="packaged"):
        resolve_graph("no-such-graph")


def test_run_with_a_bad_graph_exits_2_with_one_line_before_starting_anything(tmp_path):
    import subprocess
    from tests.procs import REPO, wolfnav_cmd
    bad = tmp_path / "bad.toml"
    bad.write_text('[[node]]\nname = "sim"\ncommand = "sim"\nrestart = "sometimes"\n')
    r = subprocess.run(wolfnav_cmd("run", "paper-s1", "--graph", str(bad), "--no-record"), cwd=REPO,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(bad) in lines[0] and "node[0].restart" in lines[0]


def test_compose_command_writes_the_file(tmp_path):
    import subprocess
    from wolfnav.launcher.compose import render
    from tests.procs import REPO, wolfnav_cmd
    out = tmp_path / "compose.yaml"
    r = subprocess.run(wolfnav_cmd("compose", "--graph", "two-robots", "-o", str(out)), cwd=REPO,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert out.read_text() == render("two-robots", "paper-s2")
