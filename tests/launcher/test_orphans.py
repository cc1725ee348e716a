"""A launcher that dies without stopping its services (SIGKILL) takes them with it: each service
gets SIGTERM from the kernel when its parent goes (PR_SET_PDEATHSIG), so nothing is left running."""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from wolfnav.netutil import pid_running

pytestmark = pytest.mark.process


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
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and any(pid_running(p) for p in pids):
            time.sleep(0.2)
        left = [p for p in pids if pid_running(p)]
        assert not left, f"services left running after the launcher died: {left}"
    finally:
        for p in pids:
            try:
                os.killpg(p, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
