"""Shared output for bench suites: a printed table, the machine it ran on, JSON under logs/bench/."""
from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np


def parse_names(text: str, allowed, field: str, what: str) -> list[str]:
    """A comma-separated option of names from `allowed`; InputError naming `field` otherwise."""
    from wolfnav.errors import InputError

    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in allowed]
    if not names or bad:
        raise InputError(f"unknown {what}(s) {bad or text!r}; choose from {', '.join(allowed)}", field=field)
    return names


def machine_info() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "numpy": np.__version__,
    }


def percentiles(samples_s, scale: float = 1e6) -> dict:
    """Median, p99 and mean of timing samples (seconds), scaled (default: to microseconds)."""
    a = np.asarray(samples_s, dtype=float) * scale
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99)), "mean": float(a.mean()), "n": int(a.size)}


def print_table(rows: list[dict], columns: list[str], title: str = "") -> None:
    if title:
        print(title)
    cells = [[_fmt(r.get(c, "")) for c in columns] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) if cells else len(c) for i, c in enumerate(columns)]
    print("  ".join(c.ljust(w) for c, w in zip(columns, widths)))
    print("  ".join("-" * w for w in widths))
    for row in cells:
        print("  ".join(v.ljust(w) for v, w in zip(row, widths)))


def _fmt(v) -> str:
    if isinstance(v, float):
        if v == 0 or 1e-3 <= abs(v) < 1e6:
            return f"{v:.4g}"
        return f"{v:.3e}"
    return str(v)


def write_json(suite: str, payload: dict, out_dir: str | os.PathLike = "logs/bench") -> Path:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    path = out / f"{suite}-{stamp}.json"
    doc = {"suite": suite, "created_utc": stamp, "machine": machine_info(), **payload}
    path.write_text(json.dumps(doc, indent=2, default=float))
    return path


class Progress:
    """A one-line progress bar on stderr (no dependency; redraws at most every 1%)."""

    def __init__(self, total: int, label: str = ""):
        self.total, self.label, self.done, self._last = max(total, 1), label, 0, -1

    def step(self, n: int = 1, note: str = "") -> None:
        self.done += n
        pct = int(100 * self.done / self.total)
        if pct != self._last or self.done == self.total:
            self._last = pct
            bar = "#" * (pct // 4)
            sys.stderr.write(f"\r{self.label} [{bar:<25}] {self.done}/{self.total} {note}\x1b[K")
            if self.done >= self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()
