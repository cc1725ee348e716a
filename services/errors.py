"""Errors that map to the exit statuses of docs/interfaces.md §2."""
from __future__ import annotations


class InputError(Exception):
    """Bad input or usage: exit 2 with one line naming the file, field and reason."""

    def __init__(self, message: str, *, source: str = "", field: str = ""):
        self.source = source
        self.field = field
        self.reason = message
        parts = [p for p in (source, field) if p]
        super().__init__(": ".join(parts + [message]))


class JobFailed(Exception):
    """The job ran but failed (goal not reached, collision, no feasible plan): exit 1."""
