"""Single wolfnav processes for tests: a router on a free loopback port, services each in their own
process group, stopped with SIGINT (SIGKILL after a bounded wait). Every process `spawn` starts is
registered until stopped, so that the pytest plugin (and an atexit hook, for an interrupted
session) kills what a failing test left behind. Waits are on sockets, liveliness or messages,
never fixed sleeps."""
from __future__ import annotations

import atexit
import os
import subprocess
import sys

from wolfnav.lifetime import stop_with_parent
from wolfnav.netutil import free_port, kill_group, stop_process_group, wait_port

# Every process spawn() started and nobody has stopped yet.
LIVE: set[subprocess.Popen] = set()


def kill_leftovers() -> list[int]:
    """SIGKILL the process group of every spawned process still running; their pids."""
    left = []
    for proc in list(LIVE):
        if proc.poll() is None:
            left.append(proc.pid)
            kill(proc)
        LIVE.discard(proc)
    return left


atexit.register(kill_leftovers)  # an interrupted session (Ctrl-C, pytest-timeout) too


def wolfnav_cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "wolfnav.cli", *args]


def spawn(args: list[str], endpoint: str | None = None, env: dict | None = None, **kw) -> subprocess.Popen:
    """Start `wolfnav ARGS...` as its own process group, connected to `endpoint`; it gets SIGTERM
    if the test process dies (as the launcher's services do)."""
    full_env = dict(os.environ)
    full_env.pop("WOLFNAV_LISTEN", None)
    if endpoint:
        full_env["WOLFNAV_CONNECT"] = endpoint
    full_env["PYTHONUNBUFFERED"] = "1"
    full_env.update(env or {})
    kw.setdefault("stdout", subprocess.PIPE)
    kw.setdefault("stderr", subprocess.PIPE)
    kw.setdefault("preexec_fn", stop_with_parent)
    proc = subprocess.Popen(wolfnav_cmd(*args), env=full_env, start_new_session=True, **kw)
    LIVE.add(proc)
    return proc


def stop(proc: subprocess.Popen, timeout_s: float = 10.0) -> int:
    """SIGINT the process group, SIGKILL it if it has not exited within timeout_s; the exit code."""
    try:
        return stop_process_group(proc, timeout_s)
    finally:
        LIVE.discard(proc)


def kill(proc: subprocess.Popen) -> None:
    kill_group(proc.pid)
    proc.wait()
    LIVE.discard(proc)


class Router:
    """`wolfnav router` on a free port; `endpoint` for everyone to connect to."""

    def __init__(self, **spawn_kw):
        self.port = free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.port}"
        self.proc = spawn(["router", "--listen", self.endpoint], **spawn_kw)
        wait_port(self.port)

    def close(self) -> int:
        return stop(self.proc)

    def __enter__(self) -> "Router":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
