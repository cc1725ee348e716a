"""`LOG | --last`: the recording a report, view or replay works on.

`--last` picks the newest recording directly under logs/ (by modification time), so the README
never needs a glob such as logs/paper-s2-*.mcap, which matches twice after a second run. A
recording is a `*.mcap` file or a rosbag2 bag folder (a folder with metadata.yaml); the bag
folder NAME/ that the recorder writes beside NAME.mcap is the same recording and is not counted
twice. A recorder restart's continuation parts (`<log>.partN.mcap`) are not candidates: they hold
the tail of a run whose first part is the recording.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from wolfnav.errors import InputError

LOGS_DIR = Path("logs")
_PART = re.compile(r"\.part\d+$")


def add_log_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", nargs="?", metavar="LOG", help="a recording: an MCAP file or a rosbag2 bag folder (or --last)")
    p.add_argument("--last", action="store_true",
                   help=f"the newest recording under {LOGS_DIR}/ (relative to the current directory)")


def newest_recording(logs_dir: Path = LOGS_DIR) -> Path:
    """The most recently modified recording directly in logs_dir, ties broken by name."""
    files = [p for p in logs_dir.glob("*.mcap") if p.is_file()]
    folders = [p for p in logs_dir.iterdir() if (p / "metadata.yaml").is_file()
               and not p.with_name(p.name + ".mcap").is_file()] if logs_dir.is_dir() else []
    found = [p for p in files + folders if not _PART.search(p.stem if p in files else p.name)]
    if not found:
        raise InputError(f"no recording (*.mcap or bag folder) in {logs_dir}/", field="--last")
    return max(found, key=lambda p: (p.stat().st_mtime_ns, p.name))


def chosen_log(args: argparse.Namespace, logs_dir: Path = LOGS_DIR, command: str = "") -> str:
    """args.log, or the newest recording for --last; exactly one of them must be given.
    With `command`, the file --last chose is named on stderr (stdout may be --json)."""
    if args.log and args.last:
        raise InputError("give LOG or --last, not both", field="--last")
    if args.last:
        path = str(newest_recording(logs_dir))
        if command:
            print(f"wolfnav {command}: --last is {path}", file=sys.stderr)
        return path
    if not args.log:
        raise InputError("no recording given: name LOG or use --last", field="LOG")
    return args.log
