"""The controller's variants (the paper's ablations and our prediction) as command-line options,
shared by `wolfnav controller` and `wolfnav run` (which passes them on). Kept apart from the node so
that the launcher reads them without importing the controller core."""
from __future__ import annotations

import argparse


def add_variant_arguments(p: argparse.ArgumentParser) -> None:
    """The controller variants (ablations and our prediction); `wolfnav run` passes them on."""
    p.add_argument("--no-adaptive-speed", action="store_true", help="idwa ablation: fixed speed weight, no ξ (29)")
    p.add_argument("--no-path-offset", action="store_true", help="idwa ablation: no offset term Mis (30)-(32)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--no-predict-motion", dest="predict_motion", action="store_false", default=None,
                   help="no moving-obstacle prediction (the paper's IDWA; the default for dwa)")
    g.add_argument("--predict-motion", dest="predict_motion", action="store_true",
                   help="predict lidar-tracked moving obstacles (ours; the default for idwa)")
    p.add_argument("--no-turn-back", dest="turn_back", action="store_false", default=True,
                   help="ours: the braking check no longer runs each mover back the way it came (a patrol "
                        "turning round), only on at its velocity (and held still, when fast)")
    p.add_argument("--braking-admissibility", action="store_true",
                   help="ours, an addition: a pair only if the robot can halt at its braking limit before every "
                        "static point and outside every tracked mover's swept area; else brake (never go on through)")


def variant_flags(args: argparse.Namespace) -> list[str]:
    """add_variant_arguments' options as given, back into command-line flags."""
    flags = []
    if args.no_adaptive_speed:
        flags.append("--no-adaptive-speed")
    if args.no_path_offset:
        flags.append("--no-path-offset")
    if args.predict_motion is not None:
        flags.append("--predict-motion" if args.predict_motion else "--no-predict-motion")
    if not getattr(args, "turn_back", True):
        flags.append("--no-turn-back")
    if getattr(args, "braking_admissibility", False):
        flags.append("--braking-admissibility")
    return flags
