"""The thin-node pattern every service follows: parse bus options, install the signal handlers,
open a Node, run the service's loop until SIGINT/SIGTERM, close cleanly, exit 0."""
from __future__ import annotations

import argparse
import faulthandler
import logging
import os
import signal
import sys
import threading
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


def setup_logging(service: str) -> logging.Logger:
    level = os.environ.get("WOLFNAV_LOG", "INFO").upper()
    logging.basicConfig(level=getattr(logging, level, logging.INFO), stream=sys.stderr,
                        format=f"%(asctime)s {service} %(levelname)s %(message)s", datefmt="%H:%M:%S")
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
    on_stop_signals(lambda signum: stop.set())
    node = Node(service, options, strict=strict, default_mode=default_mode, stop=stop, token=token)
    code = 1
    try:
        code = int(loop(node) or 0)
        return code
    finally:
        # The service's own work is done here (files finished); closing the session should take
        # milliseconds, but must never keep a stopped service alive: bound it.
        _exit_if_stuck(CLOSE_TIMEOUT_S, code)
        node.close()
