"""An unbounded queue for a service's main loop whose timed wait always ends.

CPython 3.11's `queue.SimpleQueue.get(timeout=...)` waits for ever when a signal interrupts the
wait and the handler (or a loaded machine) takes it past its deadline: the time left is then
recomputed as negative, which the lock takes for "no timeout" (later CPythons clamp it to zero).
The recorder's main thread sat in that wait after the launcher's SIGINT, with the bus quiet because
every other service had stopped: the stop was seen by both watchers, but the loop never came
back to look, and SIGKILL cut the file short (CI: stops 23 to 26; tests/backbone/test_inbox.py
shows the wait). `queue.Queue`'s wait is sound but costs about ten times as much per item. Here a
SimpleQueue keeps its speed, and a daemon thread puts a tick every `rescue_s`, so that a wait
stuck that way ends within rescue_s; `wake()` ends a wait at once (the stop path calls it).
"""
from __future__ import annotations

import queue
import threading
from typing import Any

_TICK = object()  # what the rescue thread and wake() put; never handed out


class Inbox:
    """put(item) from any thread (zenoh's callbacks); get(timeout_s) -> item or None in one loop."""

    def __init__(self, rescue_s: float = 0.2):
        self._q: queue.SimpleQueue = queue.SimpleQueue()
        self.put = self._q.put
        self._closed = threading.Event()  # Event.wait is not affected (a threading lock's timed wait)
        self._rescue_s = rescue_s
        threading.Thread(target=self._rescue, name="inbox-rescue", daemon=True).start()

    def _rescue(self) -> None:
        while not self._closed.wait(self._rescue_s):
            self._q.put(_TICK)

    def get(self, timeout_s: float) -> Any | None:
        """The next item, or None when none came within timeout_s (or a tick ended the wait)."""
        try:
            item = self._q.get(timeout=timeout_s) if timeout_s > 0 else self._q.get_nowait()
        except queue.Empty:
            return None
        return None if item is _TICK else item

    def drain(self):
        """Every item queued now, in order, without waiting."""
        while True:
            try:
                item = self._q.get_nowait()
            except queue.Empty:
                return
            if item is not _TICK:
                yield item

    def qsize(self) -> int:
        """About how many are queued (ticks included)."""
        return self._q.qsize()

    def wake(self) -> None:
        self._q.put(_TICK)

    def close(self) -> None:
        self._closed.set()
