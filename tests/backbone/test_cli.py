"""Every command of docs/interfaces.md §2 exists and answers --help; bad usage exits 2 without a traceback."""
import subprocess

import pytest

from wolfnav.cli import COMMANDS
from tests.procs import REPO, wolfnav_cmd

DOCUMENTED_COMMANDS = {"run", "plan", "replay", "report", "view", "bench", "scenarios", "sim", "mapserver",
                     "planner", "controller", "recorder", "viz", "router"}


def test_every_contract_command_is_in_the_table():
    assert DOCUMENTED_COMMANDS <= set(COMMANDS)


@pytest.mark.parametrize("name", sorted(DOCUMENTED_COMMANDS))
def test_help(name):
    r = subprocess.run(wolfnav_cmd(name, "--help"), cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert f"wolfnav {name}" in r.stdout and "not built yet" not in r.stdout + r.stderr
    if name in {"sim", "mapserver", "planner", "controller", "recorder", "viz", "router"}:
        for opt in ("--connect", "--listen", "--namespace", "--zenoh-config"):
            assert opt in r.stdout, f"{name} lacks {opt}"


def test_top_level_help_and_unknown_command():
    r = subprocess.run(wolfnav_cmd("--help"), cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and all(c in r.stdout for c in DOCUMENTED_COMMANDS)
    r = subprocess.run(wolfnav_cmd("fly"), cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "unknown command 'fly'" in r.stderr and "Traceback" not in r.stderr


def test_bad_bus_option_is_a_one_line_error():
    r = subprocess.run(wolfnav_cmd("router", "--zenoh-config", "/nonexistent.json5"), cwd=REPO,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1].startswith("wolfnav router: error: /nonexistent.json5")
    assert "Traceback" not in r.stderr
