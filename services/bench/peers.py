"""The optional peers of `wolfnav bench perf` (`pip install -e '.[peers]'`): import one, or say why not.

A peer that is not importable is skipped with one printed line naming it and the reason, and one row
in the table (so the JSON records it too); the bench never fails for a missing peer.
"""
from __future__ import annotations

import importlib
from types import ModuleType

# peer name -> (import name, how to get it); dynamic-window-approach builds from source (README)
PEERS = {
    "ompl": ("ompl", "pip install -e '.[peers]'"),
    "pyastar2d": ("pyastar2d", "pip install -e '.[peers]'"),
    "ir-sim": ("irsim", "pip install -e '.[peers]'"),
    "dynamic-window-approach": ("dwa", "pip install cython wheel && pip install --no-build-isolation dynamic-window-approach"),
}


def load(peer: str) -> tuple[ModuleType | None, str]:
    """(module, "") or (None, why it cannot be used)."""
    name, how = PEERS[peer]
    try:
        return importlib.import_module(name), ""
    except Exception as exc:  # an ImportError, or a broken build failing at import: skip either way
        return None, f"{type(exc).__name__}: {exc} (install: {how})"


def skipped(peer: str, reason: str) -> dict:
    """Print the skip line and return its row."""
    print(f"peer {peer} skipped: {reason}")
    return {"metric": f"peer {peer}", "value": "skipped", "unit": "", "target": "", "note": reason}
