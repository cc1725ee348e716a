"""SIGINT stops a service whatever its main thread is doing (issue 18, item 8).

The router that ignored SIGINT under load was stuck in its own signal handler: Python ran the
handler in the main thread while that thread held the stop Event's internal lock (inside
Event.wait), and the handler's Event.set() waited for that lock for ever. The test holds the lock
on purpose while the signal arrives."""
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.process

CHILD = textwrap.dedent("""
    import os, signal, sys, time
    from wolfnav.bus import BusOptions, Node
    node = Node("router", BusOptions(listen=["tcp/127.0.0.1:0"], connect=[]), strict=False)
    node.install_signal_handlers()
    with node.stop._cond:              # what Event.wait holds at its entry and exit
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.5)                # a Python-level handler would run here, under the lock
    print("stopped" if node.stop.wait(5) else "not stopped", flush=True)
    os._exit(0)
""")


def test_sigint_sets_stop_while_the_main_thread_holds_the_event_lock():
    proc = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE, text=True)
    try:
        out, _ = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail("the signal handler deadlocked on the stop Event's lock")
    assert out.strip() == "stopped"


LOST_BYTE = textwrap.dedent("""
    import os, signal, threading, time
    from wolfnav.bus.stopsignal import on_stop_signals
    stop = threading.Event()
    on_stop_signals(lambda signum: stop.set())
    signal.set_wakeup_fd(-1)           # the byte no longer reaches the watcher's pipe
    os.kill(os.getpid(), signal.SIGINT)
    deadline = time.monotonic() + 5
    while not stop.is_set() and time.monotonic() < deadline:
        time.sleep(0.01)               # bytecodes run: the Python-level handler gets its turn
    print("stopped" if stop.is_set() else "not stopped", flush=True)
""")


def test_sigint_stops_even_when_the_wakeup_byte_is_lost():
    # seen once under load: a recorder's watcher waited in os.read while SIGINT went unheeded
    out = subprocess.run([sys.executable, "-c", LOST_BYTE], capture_output=True, text=True, timeout=30)
    assert out.stdout.strip() == "stopped", out.stderr


def test_router_stops_on_sigint_while_busy_loops_compete(router):
    """The end-to-end form: routers stopped right after start, with two busy loops on the cores."""
    import os
    import signal
    from tests.procs import spawn, kill
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        for _ in range(8):
            proc = spawn(["router", "--listen", "tcp/127.0.0.1:0"], router)
            assert "routing" in proc.stderr.readline().decode()
            os.killpg(proc.pid, signal.SIGINT)
            try:
                assert proc.wait(10) == 0
            finally:
                kill(proc)
    finally:
        for h in hogs:
            h.kill()
            h.wait()


@pytest.mark.parametrize("argv", [["controller", "--controller", "dwa"], ["planner"]], ids=lambda a: a[0])
def test_a_service_stopped_by_sigterm_as_soon_as_it_is_alive_exits_0(argv, router, bus):
    """Whoever sees the liveliness token may stop the service at once: the watcher is in by then
    (a SIGTERM before it used to kill the process with -15)."""
    import os
    import signal
    from tests.procs import spawn, stop
    proc = spawn(argv, router)
    try:
        assert not bus("test", strict=False).wait_for([argv[0]], timeout_s=15)
        os.killpg(proc.pid, signal.SIGTERM)
        assert proc.wait(10) == 0
    finally:
        stop(proc)


DEAF = textwrap.dedent("""
    import signal, sys
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})  # both signals unheeded
    from wolfnav.cli import main
    sys.exit(main(["router", "--listen", "tcp/127.0.0.1:0"]))
""")


def test_the_launcher_stops_a_service_that_heeds_no_stop_signal_through_its_stop_pipe(tmp_path):
    # CI saw a recorder heed neither SIGINT nor SIGTERM until SIGKILL cut its file short; closing
    # the stop pipe stops the service cleanly whatever became of its signals
    _start_then_stop_cleanly([sys.executable, "-c", DEAF], "routing", tmp_path)


def _start_then_stop_cleanly(argv: list[str], ready: str, tmp_path) -> None:
    """Start argv under the launcher's supervisor, wait for `ready` in its log, stop it: it must
    exit 0 (no SIGKILL) before the SIGTERM escalation."""
    import os
    import time
    from wolfnav.launcher.supervisor import ServiceProcess, stop_all
    from wolfnav.netutil import pid_running

    s = ServiceProcess("deaf", argv, dict(os.environ), tmp_path / "deaf.log", foreign=True)
    s.start()
    try:
        deadline = time.monotonic() + 30
        while ready not in s.tail() and s.running and time.monotonic() < deadline:
            time.sleep(0.05)
        assert s.running, s.tail()
        t0 = time.monotonic()
        stop_all([s], timeout_s=10.0)
        assert s.proc.returncode == 0, f"not a clean stop (SIGKILL is -9): {s.proc.returncode}\n{s.tail()}"
        assert time.monotonic() - t0 < 10.0, "stopped only by the SIGTERM/SIGKILL escalation"
    finally:
        if pid_running(s.proc.pid):
            os.killpg(s.proc.pid, 9)
            s.proc.wait()


DEAF_NO_WATCHER = textwrap.dedent("""
    import signal, sys, threading
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})  # both signals unheeded
    start = threading.Thread.start
    def start_but_the_pipe_watcher(self):
        if self.name != "stop-pipe":
            start(self)
    threading.Thread.start = start_but_the_pipe_watcher  # and no thread reading the stop pipe
    from wolfnav.cli import main
    sys.exit(main(["recorder", "-o", sys.argv[1], "--listen", "tcp/127.0.0.1:0"]))
""")


def test_a_recorder_with_no_signals_and_no_pipe_watcher_still_stops_cleanly_from_its_loop(tmp_path):
    # CI (2026-12-17) again saw a recorder heed neither SIGINT, SIGTERM nor the stop pipe, and the
    # pipe's watcher thread was not among its stacks; its main loop was running, so it polls the pipe
    from mcap.reader import make_reader

    path = tmp_path / "deaf.mcap"
    _start_then_stop_cleanly([sys.executable, "-c", DEAF_NO_WATCHER, str(path)], "recording", tmp_path)
    with open(path, "rb") as f:
        assert make_reader(f).get_summary() is not None  # a finished file, footer and all


def test_a_stopped_service_is_stopped_cleanly_at_once_and_a_deaf_one_is_reported(tmp_path):
    """stop_all follows its stop signals with SIGCONT (a SIGSTOPped service used to sit out 13 s of
    escalation until SIGKILL), and names whoever did not end with exit 0, and how."""
    import os
    import signal
    import time
    from wolfnav.launcher.supervisor import ServiceProcess, stop_all
    from wolfnav.netutil import pid_running

    paused = ServiceProcess("router", ["router", "--listen", "tcp/127.0.0.1:0"], dict(os.environ),
                            tmp_path / "router.log")
    deaf = ServiceProcess("deaf", [sys.executable, "-c", "import signal, time; signal.signal(signal.SIGUSR1, signal.SIG_IGN); "
                                   "signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM}); "
                                   "print('ready', flush=True); time.sleep(120)"], dict(os.environ), tmp_path / "deaf.log", foreign=True)
    for s in (paused, deaf):
        s.start()
    try:
        deadline = time.monotonic() + 30
        while not ("routing" in paused.tail() and "ready" in deaf.tail()) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert "routing" in paused.tail() and "ready" in deaf.tail(), (paused.tail(), deaf.tail())
        os.kill(paused.proc.pid, signal.SIGSTOP)
        t0 = time.monotonic()
        assert stop_all([paused], timeout_s=10.0) == {}
        assert paused.proc.returncode == 0 and time.monotonic() - t0 < 10.0, paused.tail()
        assert stop_all([deaf], timeout_s=0.5, term_s=0.5) == {"deaf": "SIGKILL"}
    finally:
        for s in (paused, deaf):
            if s.proc is not None and pid_running(s.proc.pid):
                os.killpg(s.proc.pid, 9)
                s.proc.wait()
