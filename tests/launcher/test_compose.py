"""compose.yaml: generated from the default process graph (`wolfnav compose`) and current; every
service runs a real wolfnav subcommand with arguments it accepts, every endpoint points at the
router's listening port, and the router is published on loopback only. (No docker engine runs
here, so we check the file.)"""
import argparse
import importlib
from pathlib import Path

import yaml

from wolfnav.cli import COMMANDS

REPO = Path(__file__).resolve().parents[2]


def load():
    return yaml.safe_load((REPO / "compose.yaml").read_text())


def parse(command):
    name, rest = command[0], command[1:]
    assert name in COMMANDS, f"{name} is not a wolfnav subcommand"
    parser = argparse.ArgumentParser(prog=f"wolfnav {name}", exit_on_error=False)
    importlib.import_module(COMMANDS[name][0]).add_arguments(parser)
    return parser.parse_args(rest)


def test_every_service_is_a_real_subcommand_with_valid_arguments():
    doc = load()
    services = {k: v for k, v in doc["services"].items() if k != "router"}
    assert {"recorder", "mapserver", "planner", "controller", "sim"} <= set(services)
    for name, svc in services.items():
        args = parse(svc["command"])
        assert svc["command"][0] == name


def test_endpoints_agree_with_the_router():
    doc = load()
    router = doc["services"]["router"]
    listen = router["command"][router["command"].index("--listen") + 1]
    port = listen.rsplit(":", 1)[1]
    assert router["image"].startswith("eclipse/zenoh:")
    for name, svc in doc["services"].items():
        if name == "router":
            continue
        args = parse(svc["command"])
        assert args.connect == [f"tcp/router:{port}"], name
        assert svc["environment"]["WOLFNAV_CONNECT"] == f"tcp/router:{port}"
        assert "router" in svc["depends_on"]


def test_dockerfile_installs_the_project_with_the_wolfnav_entrypoint():
    text = (REPO / "Dockerfile").read_text()
    assert "pip install" in text and 'ENTRYPOINT ["wolfnav"]' in text
    for folder in ("services", "sim2d", "schemas"):
        assert f"COPY {folder}" in text


def test_compose_yaml_is_the_one_generated_from_the_default_graph():
    from wolfnav.launcher.compose import render
    assert (REPO / "compose.yaml").read_text() == render(None, "paper-s2"), \
        "compose.yaml is stale: regenerate it with `wolfnav compose -o compose.yaml`"


def test_router_port_is_published_on_loopback_only_unless_asked():
    from wolfnav.launcher.compose import render
    assert load()["services"]["router"]["ports"] == ["127.0.0.1:7447:7447"]
    opened = yaml.safe_load(render(None, "paper-s2", router_bind="0.0.0.0"))
    assert opened["services"]["router"]["ports"] == ["0.0.0.0:7447:7447"]


def test_the_two_robot_graph_composes_with_namespaced_services():
    from wolfnav.launcher.compose import render
    doc = yaml.safe_load(render("two-robots", "paper-s2"))
    for ns in ("robot1", "robot2"):
        for role in ("recorder", "mapserver", "planner", "controller", "sim"):
            svc = doc["services"][f"{ns}-{role}"]
            args = parse(svc["command"])
            assert args.namespace == ns and args.connect == ["tcp/router:7447"]
        assert doc["services"][f"{ns}-sim"]["restart"] == "no"
