"""wolfnav's pytest plugin, registered under the `pytest11` entry point: installed with wolfnav,
active in every pytest run of that environment (`-p no:wolfnav` turns it off).

Fixtures:
    wolfnav_launch   a factory: wolfnav_launch("paper-s1", nodes={...}) starts a Launch (its folder
                     under the test's tmp_path) and returns it; every one is stopped at teardown
    wolfnav_router   a `wolfnav router` process on a free loopback port; its endpoint
    wolfnav_bus      a BusClient connected to wolfnav_router

After every test, processes that wolfnav.testing.procs.spawn started and nobody stopped are
killed. A failed test using wolfnav_launch shows the last lines of each service's log in its report. Importing this module costs nothing: the kit is imported when a fixture is used.
"""
from __future__ import annotations

import pytest


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_teardown(item, nextitem):
    yield
    import sys
    procs = sys.modules.get("wolfnav.testing.procs")
    if procs is not None:  # nothing spawned if it was never imported
        procs.kill_leftovers()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    start = getattr(item, "funcargs", {}).get("wolfnav_launch")
    if rep.failed and start is not None:
        for i, run in enumerate(getattr(start, "runs", [])):
            for s in run.services:
                rep.sections.append((f"wolfnav launch {i}: {s.name}.log (last lines)", s.tail(20)))


@pytest.fixture
def wolfnav_launch(tmp_path):
    from wolfnav.testing.launch import Launch

    runs = []

    def start(scenario: str = "paper-s1", **kw) -> Launch:
        kw.setdefault("workdir", tmp_path / f"launch{len(runs)}")
        run = Launch(scenario, **kw)
        runs.append(run)
        return run.start()

    start.runs = runs
    yield start
    for run in reversed(runs):
        run.stop()


@pytest.fixture
def wolfnav_router():
    from wolfnav.testing.procs import Router

    with Router() as r:
        yield r.endpoint


@pytest.fixture
def wolfnav_bus(wolfnav_router):
    from wolfnav.testing.client import BusClient

    with BusClient(wolfnav_router) as client:
        yield client
