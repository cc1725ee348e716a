"""The thin-node pattern every service follows: parse bus options, install the signal handlers,
open a Node, run the service's loop until SIGINT/SIGTERM, close cleanly, exit 0."""
from __future__ import annotations

import argparse
import faulthandler
import gc
import logging
import os
import select
import signal
import sys
import threading
import time
from typing import Callable

from wolfnav.bus.config import BusOptions, add_bus_arguments
from wolfnav.bus.node import Node
from wolfnav.bus.stopsignal import on_stop_signals


CLOSE_TIMEOUT_S = 5.0


def _exit_if_stuck(timeout_s: float, code: int) -> None:
    """Leave the process with `code` if it is still here timeout_s from now (a hung close)."""
    import threading

    def bail() -> None:
        logging.getLogger("wolfnav.bus").warning("session close took over %.0f s: exiting anyway", timeout_s)
        logging.shutdown()
        os._exit(code)

    t = threading.Timer(timeout_s, bail)
    t.daemon = True
    t.start()


GATE_ENV = "WOLFNAV_START_GATE"  # a pipe's read end: open the session once a byte comes
STOP_PIPE_ENV = "WOLFNAV_STOP_PIPE"  # a pipe's read end: its end of file means stop


def _watch_stop_pipe(on_stop: Callable[[int], None]) -> int | None:
    """A stop that needs no signal: the launcher holds the write end of a pipe and closes it to
    stop the service (or the kernel does, when the launcher dies). The service's own loop also
    polls the pipe (the fd returned, `stop_pipe_poll`), and a pipe the watcher cannot read is
    logged, not ignored. (CI's recorder that heeded neither signal nor this pipe had seen the stop
    on every path: its loop was stuck in SimpleQueue's timed wait and never looked; bus/inbox.py.)"""
    text = os.environ.pop(STOP_PIPE_ENV, "")
    if not text:
        return None
    log = logging.getLogger("wolfnav.bus")
    try:
        fd = int(text)
    except ValueError:
        log.warning("stop pipe %r is not a file descriptor: the stop rests on signals", text)
        return None

    def watch() -> None:
        try:
            os.read(fd, 1)  # returns at end of file (or on a byte)
        except OSError as exc:  # not a pipe of ours: no stop by pipe
            log.warning("stop pipe %s unreadable (%s): the stop rests on signals and the loop's poll", fd, exc)
            return
        on_stop(signal.SIGINT)

    threading.Thread(target=watch, name="stop-pipe", daemon=True).start()
    return fd


def stop_pipe_poll(fd: int | None, on_stop: Callable[[int], None], every_s: float = 0.1) -> Callable[[], None]:
    """A check for the service's loop to call as often as it likes: at most every `every_s` it looks,
    without blocking, whether the launcher has closed (or written to) the stop pipe, and calls
    on_stop if so. A no-op without a pipe."""
    if fd is None:
        return lambda: None
    last = [time.monotonic()]

    def check() -> None:
        now = time.monotonic()
        if now - last[0] < every_s:
            return
        last[0] = now
        try:
            closed = bool(select.select([fd], [], [], 0)[0])
        except (OSError, ValueError):
            return
        if closed:
            on_stop(signal.SIGINT)
    return check


def _wait_for_gate(stop: threading.Event) -> bool:
    """Hold a service started ahead of its turn until its launcher lets it go (one byte on the
    pipe named in WOLFNAV_START_GATE): its imports and set-up overlap the others' start-up, while
    its session (and liveliness token) still opens in the graph's order. False when stopped, or
    when the pipe closes without the byte (its launcher is gone)."""
    fd = os.environ.pop(GATE_ENV, "")
    if not fd:
        return True
    gate = int(fd)
    try:
        while not stop.is_set():
            if select.select([gate], [], [], 0.05)[0]:
                return bool(os.read(gate, 1))
        return False
    finally:
        os.close(gate)


def setup_logging(service: str) -> logging.Logger:
    level = os.environ.get("WOLFNAV_LOG", "INFO").upper()
    logging.basicConfig(level=getattr(logging, level, logging.INFO), stream=sys.stderr,
                        # milliseconds: a stop, a restart or a slow first plan is told apart by them
                        format=f"%(asctime)s.%(msecs)03d {service} %(levelname)s %(message)s", datefmt="%H:%M:%S")
    return logging.getLogger(f"wolfnav.{service}")


def add_service_arguments(p: argparse.ArgumentParser) -> None:
    add_bus_arguments(p)


def run_service(service: str, args: argparse.Namespace, loop: Callable[[Node], int | None],
                strict: bool = True, default_mode: str = "peer", token: bool = True) -> int:
    """Open the node, run `loop(node)` (which must return when `node.stop` is set), close.

    token=False: the loop calls node.declare_alive() itself once it listens (see Node)."""
    setup_logging(service)
    # `kill -USR1 <pid>` prints every thread's Python stack to stderr (the service's log), even
    # when the main thread is stuck and cannot run Python signal handlers: for hangs
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    options = BusOptions.from_args(args)
    # The signal watcher goes in before the session declares the liveliness token: whoever sees the
    # service alive may stop it at once, and a SIGTERM before the watcher killed it with -15.
    stop = threading.Event()
    opened: list[Node] = []

    def on_stop(signum: int) -> None:
        stop.set()
        for n in opened:
            n.wake()
    on_stop_signals(on_stop)
    stop_fd = _watch_stop_pipe(on_stop)
    # What the imports and warm-up made (numpy, numba, message classes) stays for the process's
    # life: frozen, the collector's full passes during the run no longer walk it.
    gc.freeze()
    if not _wait_for_gate(stop):
        return 0  # stopped (or its launcher gone) before its turn came: no session was opened
    node = Node(service, options, strict=strict, default_mode=default_mode, stop=stop, token=token)
    node.stop_check = stop_pipe_poll(stop_fd, on_stop)
    opened.append(node)  # a stop before this line: next_event sees `stop` before it waits
    code = 1
    try:
        code = int(loop(node) or 0)
        return code
    finally:
        # The service's own work is done here (files finished); closing the session should take
        # milliseconds, but must never keep a stopped service alive: bound it.
        _exit_if_stuck(CLOSE_TIMEOUT_S, code)
        node.close()
