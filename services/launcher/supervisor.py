"""Service processes: each its own OS process group, stopped with SIGINT, then SIGTERM, then SIGKILL, restarted
with back-off and a bounded number of tries when it dies during a run."""
from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from wolfnav.lifetime import stop_with_parent
from wolfnav.netutil import ask_for_stacks, kill_group, signal_state

if TYPE_CHECKING:
    from wolfnav.launcher.graph import NodeSpec

log = logging.getLogger("wolfnav.launcher")


@dataclass
class ServiceProcess:
    name: str
    argv: list[str]  # wolfnav subcommand and its arguments
    env: dict[str, str]
    log_path: Path
    restartable: bool = True
    max_restarts: int = 3
    backoff_s: float = 0.5  # doubled after every restart
    proc: subprocess.Popen | None = None
    restarts: int = 0
    next_start: float = 0.0  # monotonic time before which a restart waits
    pending_restart: bool = False
    spec: "NodeSpec | None" = None  # the graph node it runs (arguments, restart policy, output)
    foreign: bool = False  # argv is a whole command line (a user's own node, wolfnav.testing), not a subcommand

    def command_line(self) -> list[str]:
        """What is executed: `python -m wolfnav.cli ARGV...`, or a foreign node's argv as given."""
        return list(self.argv) if self.foreign else [sys.executable, "-m", "wolfnav.cli", *self.argv]

    gate: int | None = None  # write end of the start gate of a service started ahead (prestart)
    _group_open: bool = False  # its process group may still have members (see end_group)
    _stop_pipe: int | None = None  # write end of the running process's stop pipe (wolfnav.bus.service)

    def start(self) -> None:
        """Start the process, or let a prestarted one go on (open its session)."""
        if self.gate is not None:
            try:
                os.write(self.gate, b"1")
            except OSError:  # it died while held: the supervisor sees the exit code
                pass
            os.close(self.gate)
            self.gate = None
            return
        self._spawn(self.env, ())

    def prestart(self) -> None:
        """Start the process now but hold it before its session opens until `start()`: its
        imports and set-up (the sim's world) overlap the other services' start-up
        (wolfnav.bus.service: the gate)."""
        from wolfnav.bus.service import GATE_ENV

        read_end, self.gate = os.pipe()
        try:
            self._spawn({**self.env, GATE_ENV: str(read_end)}, (read_end,))
        finally:
            os.close(read_end)

    def _spawn(self, env: dict[str, str], pass_fds: tuple[int, ...]) -> None:
        from wolfnav.bus.service import STOP_PIPE_ENV

        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        out = open(self.log_path, "ab")
        # the stop pipe: closing our end stops a wolfnav service even if its signals go unheeded
        stop_read, stop_write = os.pipe()  # neither end is inherited by the other services
        try:
            self.proc = subprocess.Popen(self.command_line(), env={**env, STOP_PIPE_ENV: str(stop_read)},
                                         stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                         start_new_session=True, preexec_fn=stop_with_parent,
                                         pass_fds=(*pass_fds, stop_read))
        except BaseException:
            os.close(stop_write)
            raise
        finally:
            os.close(stop_read)
            out.close()
        self._stop_pipe = stop_write
        self._group_open = True

    def _close_stop_pipe(self) -> None:
        if self._stop_pipe is not None:
            os.close(self._stop_pipe)
            self._stop_pipe = None

    def close_gate(self) -> None:
        """A held process's gate closed without letting it go: it stops without opening a session."""
        if self.gate is not None:
            os.close(self.gate)
            self.gate = None

    @property
    def running(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def died(self) -> int | None:
        """Exit code if the process has ended by itself, else None."""
        if self.proc is None:
            return None
        code = self.proc.poll()
        if code is not None:
            self.end_group()
        return code

    def schedule_restart(self, now: float) -> bool:
        """Plan the next start after a death; False once the tries are used up."""
        if not self.restartable or self.restarts >= self.max_restarts:
            return False
        self.next_start = now + self.backoff_s * (2 ** self.restarts)
        self.restarts += 1
        return True

    def end_group(self) -> None:
        """SIGKILL whatever is left of the process group once its leader has exited: children of
        a user's node that outlive it (one that ignores SIGINT, or a node that crashed). Once per
        start, right after the exit is seen, while a member left keeps the group's id in use."""
        self._close_stop_pipe()
        if self.proc is not None and self._group_open:
            self._group_open = False
            try:
                kill_group(self.proc.pid)
            except PermissionError:  # the group id was taken by processes we may not signal
                pass

    def signal(self, signum: int) -> None:
        """`signum` to the process group. A stop signal closes the stop pipe too and is followed by
        SIGCONT, as systemd does: a stopped process (SIGSTOP, a debugger's) acts on neither until
        it runs again, and the stop would wait out every timeout before ending in SIGKILL."""
        stopping = signum in (signal.SIGINT, signal.SIGTERM)
        if stopping:
            self._close_stop_pipe()
        if self.running:
            for sig in (signum, signal.SIGCONT) if stopping else (signum,):
                try:
                    os.killpg(self.proc.pid, sig)
                except ProcessLookupError:
                    pass

    def wait(self, timeout_s: float) -> bool:
        if self.proc is None:
            return True
        try:
            self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            return False
        self.end_group()
        return True

    def note(self, text: str) -> None:
        """A line from the launcher into the service's own log (kept with the run), e.g. why it is killed."""
        try:
            with open(self.log_path, "a") as f:
                f.write(f"launcher: {text}\n")
        except OSError:
            pass

    def tail(self, lines: int = 15) -> str:
        try:
            return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-lines:])
        except OSError:
            return ""


def stop_all(services: list[ServiceProcess], timeout_s: float = 10.0, term_s: float = 3.0) -> dict[str, str]:
    """SIGINT everyone at once; whoever is still there after timeout_s logs its thread stacks and
    gets SIGTERM (the other stop signal: a recorder still finishes its file), then after term_s
    SIGKILL. Returns, by name, how each one that ran ended when it did not end cleanly: "exit N"
    (N != 0), "SIGTERM" (it needed the second signal) or "SIGKILL"; a clean stop (exit 0) is left
    out. A recorder that is not clean has left its file unfinished or its counts unequal."""
    unclean: dict[str, str] = {}
    was_running = {s.name for s in services if s.running}
    for s in services:
        s.signal(signal.SIGINT)
        s.close_gate()
    deadline = time.monotonic() + timeout_s
    for s in services:
        if not s.wait(max(0.0, deadline - time.monotonic())):
            log.warning("%s did not stop within %.0f s of SIGINT: its thread stacks go to %s, then SIGTERM",
                        s.name, timeout_s, s.log_path)
            unclean[s.name] = "SIGTERM"
            if s.running:
                s.note(f"not stopped {timeout_s:.0f} s after SIGINT and its stop pipe's close: "
                       f"{signal_state(s.proc.pid)}")
                ask_for_stacks(s.proc)
            s.signal(signal.SIGTERM)
            if not s.wait(term_s):
                log.warning("%s did not stop on SIGTERM either: SIGKILL", s.name)
                unclean[s.name] = "SIGKILL"
                s.signal(signal.SIGKILL)
                s.wait(5.0)
        code = s.proc.returncode if s.proc is not None else None
        if s.name in was_running and s.name not in unclean and code not in (None, 0):
            unclean[s.name] = f"exit {code}"
    return unclean
