"""The project's process-test helpers: wolfnav.testing.procs (the testing kit users get too), with
every process started from the repository's root."""
from __future__ import annotations

from pathlib import Path

from wolfnav.netutil import free_port, stop_process_group, wait_port  # noqa: F401  (re-exported)
from wolfnav.testing import procs as _kit
from wolfnav.testing.procs import LIVE, Router, kill, kill_leftovers, stop, wolfnav_cmd  # noqa: F401

REPO = Path(__file__).resolve().parent.parent


def spawn(args: list[str], endpoint: str | None = None, env: dict | None = None, **kw):
    """wolfnav.testing.procs.spawn, in the repository's root unless told otherwise."""
    kw.setdefault("cwd", REPO)
    return _kit.spawn(args, endpoint, env, **kw)


def communicate_all(procs, timeout_s: float = 300) -> list[tuple[int, str, str]]:
    """(exit status, stdout, stderr) of processes started together, waited for in turn; whichever is
    still running when a wait fails is killed with its group."""
    results = []
    try:
        for proc in procs:
            out, err = proc.communicate(timeout=timeout_s)
            results.append((proc.returncode, out, err))
    finally:
        for proc in procs:
            if proc.poll() is None:
                kill(proc)
    return results
