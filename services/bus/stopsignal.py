"""SIGINT/SIGTERM turned into a callback that runs in a thread of its own.

Why not a plain `signal.signal` handler that sets an Event: Python runs handlers in the main
thread between bytecodes, so (1) a handler that takes a lock the main thread already holds
deadlocks for good (Event.set() inside Event.wait(): a router ignored SIGINT under load that
way), and (2) a signal the kernel hands to one of zenoh's threads waits until the main thread
next executes bytecode. Here the C-level handler writes the signal number to a pipe
(`signal.set_wakeup_fd`, no lock, no GIL needed) and a daemon thread reading the pipe calls
`on_stop`, whatever the main thread is doing.

The Python-level handler is a second path to the same callback, for a stop byte that never
reaches the pipe. (The recorder that seemed to ignore SIGINT under load had its stop set; its main
thread was stuck in SimpleQueue's timed wait and never looked: bus/inbox.py.) It runs in the main
thread between bytecodes, so it must not take a lock there: it starts a raw thread
(_thread.start_new_thread takes no Python-level lock) that calls `on_stop`. `on_stop` may thus
run twice for one signal; it must be idempotent (setting an Event is).
"""
from __future__ import annotations

import _thread
import os
import signal
import threading
from typing import Callable

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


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

    def in_main_thread(signum, frame) -> None:
        """Keeps the default action (exit) away, and calls on_stop from a raw thread (see above)."""
        _thread.start_new_thread(on_stop, (signum,))

    threading.Thread(target=watch, name="stop-signals", daemon=True).start()
    signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
    for signum in STOP_SIGNALS:
        signal.signal(signum, in_main_thread)
