"""Processes that end with the one that started them (Linux's PR_SET_PDEATHSIG: the kernel sends
the child SIGTERM when its parent ends; elsewhere nothing happens).

The launcher's services run in sessions of their own, so that a Ctrl-C reaches the launcher alone,
which stops them in order; a launcher killed with SIGKILL left its whole graph running. A bench's
worker processes and the `wolfnav run` each of them starts were left running when the bench alone
was sent SIGTERM (a `timeout`, a CI job's kill): the workers waited on a queue nobody would fill,
and the runs drove on to their end. SIGTERM, not SIGKILL: a recorder still finishes its file.
"""
from __future__ import annotations

import os
import signal

PR_SET_PDEATHSIG = 1


def _load_prctl():
    try:
        import ctypes
        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):  # not Linux: nothing to set
        return None


_PRCTL = _load_prctl()  # looked up here, in the parent: the child between fork and exec does no imports


def stop_with_parent() -> None:
    """subprocess's preexec_fn: SIGTERM the child when the process (the thread) that starts it ends."""
    if _PRCTL is not None:
        _PRCTL(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)


def die_with_parent(parent_pid: int) -> None:
    """In a forked worker (a process pool's initializer): SIGTERM when its parent ends; a parent
    already gone by now counts as ending now."""
    stop_with_parent()
    if os.getppid() != parent_pid:
        os.kill(os.getpid(), signal.SIGTERM)
