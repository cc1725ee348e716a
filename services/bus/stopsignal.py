"""SIGINT/SIGTERM turned into a callback that runs in a thread of its own.

Why not a plain `signal.signal` handler that sets an Event: Python runs handlers in the main
thread between bytecodes, so (1) a handler that takes a lock the main thread already holds
deadlocks for good (Event.set() inside Event.wait(): a router ignored SIGINT under load that
way), and (2) a signal the kernel hands to one of zenoh's threads waits until the main thread
next executes bytecode. Here the C-level handler writes the signal number to a pipe
(`signal.set_wakeup_fd`, no lock, no GIL needed) and a daemon thread reading the pipe calls
`on_stop`, whatever the main thread is doing.
"""
from __future__ import annotations

import os
import signal
import threading
from typing import Callable

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _ignore(signum, frame) -> None:
    """Python-level handler: its only job is to keep the default action (exit) away; the pipe
    carries the signal to the watcher."""


def on_stop_signals(on_stop: Callable[[int], None]) -> None:
    """Call `on_stop(signum)` from a watcher thread on every SIGINT or SIGTERM. Main thread only."""
    read_fd, write_fd = os.pipe()
    os.set_blocking(write_fd, False)  # set_wakeup_fd requires it; a full pipe drops a byte, not the process

    def watch() -> None:
        while True:
            data = os.read(read_fd, 64)
            if not data:
                return
            for signum in data:
                if signum in STOP_SIGNALS:
                    on_stop(signum)

    threading.Thread(target=watch, name="stop-signals", daemon=True).start()
    signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
    for signum in STOP_SIGNALS:
        signal.signal(signum, _ignore)
