"""wolfnav.bus.inbox: a loop's timed wait ends even when a signal's handler takes it past the
deadline (CPython 3.11's SimpleQueue.get(timeout) then waits for ever: the recorder that heeded
neither SIGINT, SIGTERM nor its stop pipe in CI sat in that wait)."""
import subprocess
import sys
import textwrap

CHILD = textwrap.dedent("""
    import os, queue, signal, sys, threading, time
    from wolfnav.bus.inbox import Inbox
    kind = sys.argv[1]
    q = Inbox() if kind == "inbox" else queue.SimpleQueue()
    signal.signal(signal.SIGUSR2, lambda signum, frame: time.sleep(0.1))  # past the 50 ms deadline
    def signals():
        for _ in range(5):
            time.sleep(0.3)
            os.kill(os.getpid(), signal.SIGUSR2)
    threading.Thread(target=signals, daemon=True).start()
    t0, waits = time.monotonic(), 0
    while time.monotonic() - t0 < 3.0:
        if kind == "inbox":
            assert q.get(0.05) is None
        else:
            try:
                q.get(timeout=0.05)
            except queue.Empty:
                pass
        waits += 1
    print(waits, flush=True)
""")


def _waits(kind: str) -> int | None:
    """How many 50 ms waits the loop got through in 3 s with five slow signals; None: it hung."""
    try:
        out = subprocess.run([sys.executable, "-c", CHILD, kind], capture_output=True, text=True, timeout=15)
    except subprocess.TimeoutExpired:
        return None
    assert out.returncode == 0, out.stderr
    return int(out.stdout)


def test_a_wait_interrupted_past_its_deadline_still_ends():
    waits = _waits("inbox")
    assert waits is not None, "the inbox's wait did not end"
    assert waits >= 20  # 3 s of 50 ms waits, less the 0.5 s the handlers slept


def test_inbox_hands_items_in_order_and_drains_without_its_ticks():
    from wolfnav.bus.inbox import Inbox

    box = Inbox(rescue_s=0.01)
    for i in range(3):
        box.put(i)
    assert box.get(0.1) == 0
    box.wake()
    import time
    time.sleep(0.05)  # ticks from the rescue thread in between
    box.put(3)
    assert list(box.drain()) == [1, 2, 3]
    assert box.get(0.0) is None
    box.close()
