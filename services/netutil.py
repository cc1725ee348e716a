"""Loopback and child-process helpers shared by the launcher, the benches and the tests."""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import time
from pathlib import Path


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


def group_members(pgid: int) -> list[int]:
    """The processes of group `pgid` that still run (zombies left out, as in pid_running)."""
    members = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                state, _ppid, pgrp = f.read().rsplit(")", 1)[1].split()[:3]
        except (OSError, ValueError):  # gone while we looked
            continue
        if int(pgrp) == pgid and state != "Z":
            members.append(int(entry))
    return members


def kill_group(pgid: int, timeout_s: float = 5.0) -> list[int]:
    """SIGKILL every member of process group `pgid` and wait until none of them runs; what still
    runs after timeout_s (a process stuck in the kernel). kill() only queues the signal: on a loaded
    machine members of a group just killed were seen running for a while after it returned, and a
    caller that promises "nothing left" must not return before they are gone."""
    if not _send(os.killpg, pgid, signal.SIGKILL):
        return []
    deadline = time.monotonic() + timeout_s
    while (left := group_members(pgid)) and time.monotonic() < deadline:
        time.sleep(0.005)
    return left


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


def signal_state(pid: int) -> str:
    """What the kernel says of a process that will not stop: per stop signal whether it is pending,
    blocked, ignored or caught (/proc/PID/status masks), its thread count, and its open pipes
    (/proc/PID/fd). A recorder in CI heeded neither SIGINT, SIGTERM nor its stop pipe while its
    loop ran and SIGUSR1 worked; this line, written beside its stacks, tells which it was."""
    try:
        status = dict(line.split(":\t", 1) for line in Path(f"/proc/{pid}/status").read_text().splitlines()
                      if ":\t" in line)
    except (OSError, ValueError) as exc:
        return f"no /proc/{pid}/status ({exc})"
    out = []
    for name, signum in (("SIGINT", signal.SIGINT), ("SIGTERM", signal.SIGTERM)):
        bit = 1 << (int(signum) - 1)
        flags = [what for what, key in (("pending", "SigPnd"), ("group-pending", "ShdPnd"), ("blocked", "SigBlk"),
                                        ("ignored", "SigIgn"), ("caught", "SigCgt"))
                 if int(status.get(key, "0").strip() or "0", 16) & bit]
        out.append(f"{name} {'/'.join(flags) or 'default action'}")
    pipes = []
    try:
        for fd in sorted(os.listdir(f"/proc/{pid}/fd"), key=int):
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
            if target.startswith("pipe:"):
                pipes.append(f"{fd}={target}")
    except OSError:
        pass
    return f"{', '.join(out)}; threads {status.get('Threads', '?').strip()}; pipes {' '.join(pipes) or 'none'}"


def stop_process_group(proc: subprocess.Popen, timeout_s: float = 10.0) -> int:
    """SIGINT a child started with start_new_session=True; if it has not exited within timeout_s,
    `ask_for_stacks`, then SIGKILL its group. Whatever of the group outlives the child is
    SIGKILLed too, and gone when this returns. Its exit code."""
    if proc.poll() is None:
        _send(os.killpg, proc.pid, signal.SIGINT)
        _send(os.killpg, proc.pid, signal.SIGCONT)  # a stopped (SIGSTOP) group acts on the SIGINT at once
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            ask_for_stacks(proc)
            _send(os.killpg, proc.pid, signal.SIGKILL)
            proc.wait()
    kill_group(proc.pid)  # members that outlived the leader (children ignoring SIGINT)
    return proc.returncode
