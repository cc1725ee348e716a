"""`wolfnav router`: a zenoh session in router mode, for setups without zenohd.

Services connect to it (default tcp/127.0.0.1:7447); peers then find each other by gossip.
"""
from __future__ import annotations

import argparse

from wolfnav.bus.config import DEFAULT_ROUTER
from wolfnav.bus.service import add_service_arguments, run_service


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_service_arguments(p)
    p.set_defaults(mode="router")


def main(args: argparse.Namespace) -> int:
    import os
    if not args.listen and not (args.zenoh_config or os.environ.get("WOLFNAV_ZENOH_CONFIG")):
        args.listen = [DEFAULT_ROUTER]

    def loop(node) -> int:
        import logging
        where = ", ".join(args.listen) if args.listen else f"the endpoints of {args.zenoh_config}"
        logging.getLogger("wolfnav.router").info("routing on %s", where)
        node.wait_stopped()
        return 0

    return run_service("router", args, loop, strict=False, default_mode="router")
