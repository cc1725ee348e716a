"""What `wolfnav bench chaos` reads after the fact: tracebacks in service logs, the launcher's
restart lines, and the recording's parts (ground-truth pose, what a killed recorder lost).

    last_traceback(text)          # the exception line of the last traceback in a log, or None
    launcher_exits(text)          # [(service, exit status)] in the order the launcher saw them
    recording_parts(record)       # [run.mcap, run.part2.mcap, ...] that exist
    final_pose(parts, exclude)    # the sim's last odom (x, y, sim t) over every part
"""
from __future__ import annotations

import re
from pathlib import Path

TRACEBACK_HEAD = "Traceback (most recent call last):"
_EXIT_LINE = re.compile(r"\b(\w+) exited with status (-?\d+)")
_RESTART_LINE = re.compile(r"\brestarted (\w+) \(try ")


def tracebacks(text: str) -> list[str]:
    """The exception line ("ValueError: ...") closing each traceback in `text`, in order.

    A traceback is its head line, then indented frame lines (File ..., the source, ^^^ markers);
    the first line that is not indented is the exception. Chained exceptions ("During handling
    ...") are each a traceback of their own; the last one is what killed the process.
    """
    out = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].rstrip().endswith(TRACEBACK_HEAD):
            j = i + 1
            while j < len(lines) and (lines[j].startswith((" ", "\t")) or not lines[j].strip()):
                j += 1
            if j < len(lines):
                out.append(lines[j].strip())
            i = j
        else:
            i += 1
    return out


def last_traceback(text: str) -> str | None:
    found = tracebacks(text)
    return found[-1] if found else None


def launcher_exits(text: str) -> list[tuple[str, int]]:
    """Every "<service> exited with status N" the launcher logged: deaths it saw, in order."""
    return [(mt.group(1), int(mt.group(2))) for mt in _EXIT_LINE.finditer(text)]


def launcher_restarts(text: str) -> dict[str, int]:
    """Restarts per service from the launcher's "restarted <service> (try n/N)" lines (for a run
    whose summary never came)."""
    out: dict[str, int] = {}
    for mt in _RESTART_LINE.finditer(text):
        out[mt.group(1)] = out.get(mt.group(1), 0) + 1
    return out


def recording_parts(record: Path) -> list[Path]:
    """The recording and the parts that restarted recorders wrote beside it (<stem>.partN), in order."""
    def number(p: Path) -> int:
        tail = p.stem.rsplit(".part", 1)[-1]
        return int(tail) if tail.isdigit() else 0

    parts = [p for p in record.parent.glob(f"{record.stem}.part*{record.suffix}") if number(p) >= 2]
    return ([record] if record.exists() else []) + sorted(parts, key=number)


def part_path(record: Path, restart: int) -> Path:
    """The file the recorder of restart number `restart` (0: the first start) writes."""
    return record if restart == 0 else record.with_name(f"{record.stem}.part{restart + 1}{record.suffix}")


def read_part(path: Path):
    """A part through the project's reader (which recovers a killed recorder's file), or None."""
    from wolfnav.errors import InputError
    from wolfnav.logs.reader import read_log

    try:
        return read_log(path)
    except (InputError, OSError, ValueError):
        return None


def final_pose(logs: list, exclude: set[bytes]) -> tuple[float, float, float] | None:
    """(x, y, sim t) of the latest odom across the parts, payloads in `exclude` left out (the
    bench's own publications: a spoofed pose must not count as ground truth)."""
    from wolfnav.schemas import codec
    from wolfnav.schemas.messages import odom_state, to_sec

    best = None
    for log in logs:
        if log is None:
            continue
        for msg in log.messages:
            if msg.key != "odom" or not msg.type or msg.data in exclude:
                continue
            try:
                odom = codec.decode(msg.type, msg.data)
            except codec.DecodeError:
                continue
            t = to_sec(odom.header.stamp)
            if best is None or t >= best[2]:
                x, y, *_ = odom_state(odom)
                best = (x, y, t)
    return best


def part_span(log) -> tuple[int, int, int] | None:
    """(messages, first log_time ns, last log_time ns) of a part, None when it holds nothing."""
    if log is None or not log.messages:
        return None
    times = [msg.log_time_ns for msg in log.messages]
    return len(times), min(times), max(times)
