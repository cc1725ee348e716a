"""`wolfnav view LOG|--last [-o FILE.rrd]`: a recording (MCAP file or rosbag2 bag folder) as a Rerun
recording (entities: wolfnav.viz.rerun_log).

With -o, or without a display, it writes the .rrd (default: LOG with the .rrd suffix); with a
display and no -o it spawns the Rerun viewer and streams to it.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from wolfnav.logs.latest import add_log_argument, chosen_log
from wolfnav.logs.reader import read_log
from wolfnav.viz.rerun_log import RerunLogger, has_display


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_log_argument(p)
    p.add_argument("-o", "--output", metavar="FILE.rrd", help="write a .rrd instead of opening the viewer")


def convert(log_path: str, rrd_path: str | None, spawn: bool = False) -> int:
    """Log every drawable message of the recording; returns how many were logged."""
    import rerun as rr

    log = read_log(log_path)
    if log.recovered:
        print(f"wolfnav view: note: {log.note}", file=sys.stderr)
    rec = rr.RecordingStream("wolfnav", recording_id=Path(log_path).stem)
    if spawn:
        rec.spawn()
    else:
        rec.save(rrd_path)
    try:
        radius = float(log.meta.get("robot_radius_m", 0.2))
    except ValueError:
        radius = 0.2
    viz = RerunLogger(rec, robot_radius_m=radius)
    n = 0
    for msg, decoded in log.iter_decoded():  # a Twist cmd_vel comes stamped (wolfnav.logs.reader)
        n += viz.log_message(msg.key, decoded)
    rec.flush()
    rec.disconnect()
    return n


def main(args: argparse.Namespace) -> int:
    args.log = chosen_log(args, command="view")
    spawn = args.output is None and has_display()
    log = Path(args.log)  # a bag folder such as run.part2 keeps its whole name: run.part2.rrd
    out = args.output or str(log.with_name(log.name + ".rrd") if log.is_dir() else log.with_suffix(".rrd"))
    n = convert(args.log, None if spawn else out, spawn)
    print(f"{n} messages sent to the Rerun viewer" if spawn else f"{n} messages written to {out}")
    return 0
