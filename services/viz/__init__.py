"""Rerun views of a run: rerun_log (shared logging), view_cli (from a log), node (live from the bus)."""
