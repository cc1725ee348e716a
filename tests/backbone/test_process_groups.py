"""Stopping a process group leaves nothing running when the call returns.

kill() only queues SIGKILL; each member is gone once the kernel has run its exit. The teardown test
once found a user node's SIGKILLed child still running right after its launch had stopped (CI,
load about 10). A leader with twenty such children makes the window wide on any machine: before
the wait, 19 or 20 of them were still running when stop_process_group returned, 5 times in 5."""
import subprocess
import sys
import textwrap

import pytest

from wolfnav.netutil import group_members, pid_running, stop_process_group

pytestmark = pytest.mark.process

LEADER = textwrap.dedent("""
    import signal, subprocess, sys, time
    child = "import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); print(flush=True); time.sleep(600)"
    kids = [subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE) for _ in range(20)]
    for k in kids:
        k.stdout.readline()  # each one ignores SIGINT by now
    print(" ".join(str(k.pid) for k in kids), flush=True)
    time.sleep(600)
""")


def test_no_member_of_a_stopped_group_runs_when_the_stop_returns():
    leader = subprocess.Popen([sys.executable, "-c", LEADER], stdout=subprocess.PIPE, text=True,
                              start_new_session=True)
    try:
        kids = [int(p) for p in leader.stdout.readline().split()]
        assert len(kids) == 20 and set(kids) <= set(group_members(leader.pid))
        stop_process_group(leader, timeout_s=10)
        assert [p for p in kids if pid_running(p)] == []
        assert group_members(leader.pid) == []
    finally:
        stop_process_group(leader, timeout_s=1)


def test_signal_state_says_how_a_process_takes_the_stop_signals_and_names_its_pipes():
    # what the launcher writes into a deaf service's log beside its stacks (supervisor.stop_all)
    import signal as _signal
    from wolfnav.netutil import signal_state

    code = ("import os, signal, sys, time\n"
            "signal.signal(signal.SIGINT, lambda *a: None)\n"
            "signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGTERM])\n"
            "r, w = os.pipe()\n"
            "print(r, flush=True)\n"
            "time.sleep(30)\n")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        fd = child.stdout.readline().strip()
        state = signal_state(child.pid)
        assert "SIGINT caught" in state and "SIGTERM blocked" in state, state
        assert f" {fd}=pipe:" in f" {state.split('pipes ', 1)[1]}", state
    finally:
        child.send_signal(_signal.SIGKILL)
        child.wait(5)
    assert signal_state(child.pid).startswith("no /proc/")
