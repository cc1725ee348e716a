"""A launcher that dies without stopping its services (SIGKILL) takes them with it, and a bench sent
SIGTERM takes its workers and their runs: each child gets SIGTERM from the kernel when its parent
goes (PR_SET_PDEATHSIG, wolfnav.lifetime), so nothing is left running."""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from wolfnav.netutil import pid_running
from tests.procs import kill, spawn

pytestmark = pytest.mark.process


def still_running_after(pids, timeout_s: float) -> list[int]:
    """Those of pids still running once all have ended or timeout_s has passed."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and any(pid_running(p) for p in pids):
        time.sleep(0.1)
    return [p for p in pids if pid_running(p)]


def test_services_stop_when_the_launcher_is_killed(tmp_path):
    record = tmp_path / "run.mcap"
    launcher = subprocess.Popen([sys.executable, "-m", "wolfnav.cli", "run", "paper-s1", "--rate", "1",
                                 "--record", str(record), "--json"], cwd=tmp_path, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)
    state = tmp_path / "run.services" / "run.json"
    pids: list[int] = []
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not pids:
            if state.exists():
                try:
                    pids = [int(p) for p in json.loads(state.read_text())["pids"].values()]
                except (ValueError, KeyError):
                    pass
            time.sleep(0.2)
        assert pids, "the launcher never wrote its run.json"
        os.killpg(launcher.pid, signal.SIGKILL)
        launcher.wait()
        left = still_running_after(pids, 20)
        assert not left, f"services left running after the launcher died: {left}"
    finally:
        for p in pids:
            try:
                os.killpg(p, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass


def _descendants(pid: int) -> set[int]:
    """Every live process below pid (from /proc's parent links)."""
    children: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(d))
    out, todo = set(), [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.add(c)
            todo.append(c)
    return out


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads /proc")
def test_a_bench_sent_sigterm_takes_its_workers_and_their_runs_with_it(tmp_path):
    """SIGTERM to the bench alone (a `timeout`, a CI job's kill) left its pool workers waiting and
    their `wolfnav run`s driving on; now every process below it ends too (wolfnav.lifetime)."""
    worlds = tmp_path / "worlds"
    worlds.mkdir()
    (worlds / "long-trip.toml").write_text(LONG_TRIP)
    bench = spawn(["bench", "nav", str(worlds), "--methods", "gsgwo+idwa", "--jobs", "1", "--out", str(tmp_path / "out")])
    seen: set[int] = set()
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and bench.poll() is None:
            seen |= _descendants(bench.pid)
            if any(b" run " in _cmdline(p) for p in seen):  # a run is under way
                break
            time.sleep(0.05)
        else:
            pytest.fail("no `wolfnav run` started under the bench within 60 s")
        seen |= _descendants(bench.pid)
        os.kill(bench.pid, signal.SIGTERM)
        bench.wait(20)
        left = still_running_after(seen, 30)
        assert not left, f"still running after the bench's SIGTERM: {[_cmdline(p) for p in left]}"
    finally:
        for p in seen:
            if pid_running(p):
                os.kill(p, signal.SIGKILL)
        if bench.poll() is None:
            kill(bench)


def _cmdline(pid: int) -> bytes:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ")
    except OSError:
        return b""


LONG_TRIP = """name = "long-trip"
[world]
bounds = [-1.0, -1.0, 40.0, 1.0]
[robot]
radius = 0.2
start = [0.0, 0.0]
goal = [38.0, 0.0]
[meta]
shortest_path_m = 38.0
"""
