"""Loopback and child-process helpers shared by the launcher, the benches and the tests."""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import time


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_port(port: int, timeout_s: float = 10.0) -> None:
    """Block until something accepts connections on 127.0.0.1:port, or raise TimeoutError."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return
        except OSError:
            time.sleep(0.02)
    raise TimeoutError(f"nothing listens on 127.0.0.1:{port} after {timeout_s} s")


def pid_running(pid: int) -> bool:
    """Whether `pid` runs (a zombie nobody has reaped yet counts as gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return False


def _send(send, pid: int, signum: int) -> bool:
    """`send(pid, signum)` (os.kill or os.killpg); False when the process is already gone."""
    try:
        send(pid, signum)
    except ProcessLookupError:
        return False
    return True


def ask_for_stacks(proc: subprocess.Popen, wait_s: float = 1.0) -> None:
    """SIGUSR1 to a child that will not stop: a wolfnav service writes every thread's Python stack
    into its log (faulthandler, services/bus/service.py), so a hang says where before the SIGKILL."""
    if not _send(os.kill, proc.pid, signal.SIGUSR1):
        return
    try:
        proc.wait(wait_s)
    except subprocess.TimeoutExpired:
        pass


def stop_process_group(proc: subprocess.Popen, timeout_s: float = 10.0) -> int:
    """SIGINT a child started with start_new_session=True; if it has not exited within timeout_s,
    `ask_for_stacks`, then SIGKILL its group. Whatever of the group outlives the child is
    SIGKILLed too. Its exit code."""
    if proc.poll() is None:
        _send(os.killpg, proc.pid, signal.SIGINT)
        _send(os.killpg, proc.pid, signal.SIGCONT)  # a stopped (SIGSTOP) group acts on the SIGINT at once
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            ask_for_stacks(proc)
            _send(os.killpg, proc.pid, signal.SIGKILL)
            proc.wait()
    _send(os.killpg, proc.pid, signal.SIGKILL)  # members that outlived the leader (children ignoring SIGINT)
    return proc.returncode
