"""The layers of wolfnav (services/world/__init__.py states them), kept by what imports what.

Robot code (planner, controller) runs on a real robot: importing it must not pull in the simulator,
pymunk, or the tools' plotting and viewing libraries, and neither may import the other. The
simulator uses only the bus and the neutral models. Each import runs in a fresh interpreter (what
an earlier test imported must not hide a leak), and a look at the source finds the imports that
sit inside functions, which importing a module does not run.
"""
from __future__ import annotations

import ast
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from tests.procs import REPO

NEUTRAL = ("wolfnav.errors", "wolfnav.topics", "wolfnav.mapgrid", "wolfnav.costmap", "wolfnav.replan", "wolfnav.schemas",
           "wolfnav.world", "wolfnav.params")
BUS = ("wolfnav.bus",)
TOOLS_ONLY = ("pymunk", "rerun", "matplotlib")  # the simulator's physics, the viewer, the figures

ROBOT_MODULES = {
    "controller": ["wolfnav.controller", "wolfnav.controller.node", "wolfnav.controller.handler",
                   "wolfnav.controller.core"],
    "planner": ["wolfnav.planner", "wolfnav.planner.node", "wolfnav.planner.handler", "wolfnav.planner.core",
                "wolfnav.planner.plan_cli"],
}
# What else each may reach: the offline `wolfnav plan` rasterizes the scenario with the map server's code.
ROBOT_EXTRA = {"controller": (), "planner": ("wolfnav.mapserver",)}


def _within(name: str, prefixes) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def _modules_after_import(module: str) -> list[str]:
    code = f"import importlib, json, sys; importlib.import_module({module!r}); print(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=REPO)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.splitlines()[-1])


def _package_modules(folder: str, package: str) -> list[str]:
    return [package] + [f"{package}.{p.stem}" for p in sorted((REPO / folder).glob("*.py")) if p.stem != "__init__"]


def _imports_in_source(path: Path) -> set[str]:
    """Every module an import statement in the file names, wherever it stands (functions too)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)  # `from wolfnav import topics`
    return names


@pytest.mark.parametrize("package,module", [(p, m) for p, ms in ROBOT_MODULES.items() for m in ms])
def test_robot_code_imports_neither_the_simulator_nor_the_tools(package, module):
    loaded = _modules_after_import(module)
    assert not [m for m in loaded if _within(m, TOOLS_ONLY)], f"{module} pulls in {TOOLS_ONLY}"
    allowed = ("wolfnav." + package, *NEUTRAL, *BUS, *ROBOT_EXTRA[package])
    leaks = [m for m in loaded if m.startswith("wolfnav.") and not _within(m, allowed)]
    assert not leaks, f"{module} imports {leaks}"


@pytest.mark.parametrize("module", _package_modules("sim2d", "wolfnav.sim2d"))
def test_the_simulator_uses_only_the_bus_and_the_neutral_models(module):
    loaded = _modules_after_import(module)
    leaks = [m for m in loaded if m.startswith("wolfnav.") and not _within(m, ("wolfnav.sim2d", *NEUTRAL, *BUS))]
    assert not leaks, f"{module} imports {leaks}"


@pytest.mark.parametrize("module", _package_modules("services/world", "wolfnav.world"))
def test_the_world_model_stands_alone(module):
    loaded = _modules_after_import(module)
    leaks = [m for m in loaded if m.startswith("wolfnav.") and not _within(m, ("wolfnav.world", "wolfnav.errors", "wolfnav.params"))]
    assert not leaks, f"{module} imports {leaks}"
    assert not [m for m in loaded if _within(m, TOOLS_ONLY)]


@pytest.mark.parametrize("folder,forbidden", [
    ("services/controller", ("wolfnav.planner", "wolfnav.sim2d")),
    ("services/planner", ("wolfnav.controller", "wolfnav.sim2d")),
])
def test_no_module_of_robot_code_names_the_other_or_the_simulator(folder, forbidden):
    for path in sorted((REPO / folder).glob("*.py")):
        bad = sorted(n for n in _imports_in_source(path) if _within(n, forbidden))
        assert not bad, f"{path.relative_to(REPO)} imports {bad}"


@pytest.mark.parametrize("folder,allowed", [
    ("sim2d", ("wolfnav.sim2d", *NEUTRAL, *BUS)),
    ("services/world", ("wolfnav.world", "wolfnav.errors", "wolfnav.params")),
])
def test_no_module_of_a_lower_layer_names_a_higher_one(folder, allowed):
    for path in sorted((REPO / folder).glob("*.py")):
        bad = sorted(n for n in _imports_in_source(path)
                     if n.startswith("wolfnav.") and not _within(n, allowed))
        assert not bad, f"{path.relative_to(REPO)} imports {bad}"


def test_pyproject_lists_every_package_folder():
    """setuptools' explicit `packages` list against the folders with an __init__.py, mapped through
    package-dir: a new subpackage left off the list would be missing from the wheel."""
    tool = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert tool["package-dir"] == {"wolfnav": "services", "wolfnav.sim2d": "sim2d", "wolfnav.schemas": "schemas"}
    found = set()
    for package, folder in tool["package-dir"].items():
        for init in (REPO / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(REPO / folder)
            found.add(".".join((package, *rel.parts)))
    assert set(tool["packages"]) == found
    assert len(tool["packages"]) == len(found)  # and none twice
