"""A bus client for tests: publish and await ROS 2 messages by key, with the project's codec.

    bus = BusClient("tcp/127.0.0.1:7447")        # or Launch.bus, already connected to the run
    bus.subscribe("cmd_vel", "odom")             # keep what comes from now on (latched keys: the last one too)
    bus.publish("goal_pose", m.pose_stamped(0.0, 3.0, 1.0))
    plan = bus.latest("plan")                    # a latched read: the cached one, or the first to come
    odom = bus.wait_for("odom", lambda o: o.pose.pose.position.x > 1.0, timeout_s=20)
    bus.wait_until(lambda: len(bus.received("cmd_vel")) >= 10)

Keys are those of wolfnav.topics (the type comes from there); messages are the decoded rosbags
objects every service sees (wolfnav.schemas.messages builds them). A payload that does not decode
is dropped and counted, as in a service. No wait sleeps: every wait is on a condition that each
arriving message notifies, bounded by a timeout that raises TimeoutError saying what was seen.
"""
from __future__ import annotations

import threading
import time
from typing import Any, Callable

from wolfnav import topics
from wolfnav.bus import BusOptions, Node

DEFAULT_TIMEOUT_S = 10.0


class BusClient:
    """One test-side session (or the given Node) free to use any key of the topic table."""

    def __init__(self, endpoint: str | None = None, *, namespace: str = "", node: Node | None = None):
        self._own = node is None
        # A zenoh client, not a peer: everything it sends goes through the router in the order
        # published. Two peers open a direct link a moment after they meet, and a sample sent just
        # after that switch can overtake one still on its way through the router (a scan before
        # its plan: the controller answered "no plan" to a replayed scan).
        self.node = node or Node("test", BusOptions(connect=[endpoint] if endpoint else [], namespace=namespace,
                                                    mode="client" if endpoint else ""),
                                 strict=False, token=False)
        self._cond = threading.Condition()
        self._msgs: dict[str, list[Any]] = {}
        self._pubs: dict[str, Any] = {}

    # --- publishing -----------------------------------------------------------------------------
    def publish(self, key: str, msg: Any) -> None:
        """Put one message on `key` (a latched key keeps it for late joiners)."""
        if key not in self._pubs:
            self._pubs[key] = self.node.publisher(key)
        self._pubs[key].put(msg)

    def wait_matched(self, key: str, timeout_s: float = DEFAULT_TIMEOUT_S) -> None:
        """Block until someone subscribes `key` (so that a plain, unlatched message is heard)."""
        if key not in self._pubs:
            self._pubs[key] = self.node.publisher(key)
        if not self._pubs[key].wait_matched(timeout_s):
            raise TimeoutError(f"nobody subscribed {key!r} within {timeout_s:g} s")

    # --- receiving ------------------------------------------------------------------------------
    def subscribe(self, *keys: str) -> "BusClient":
        """Keep every message of these keys from now on (latched ones: the cached one at once)."""
        for key in keys:
            if key in self._msgs:
                continue
            topics.topic(key)  # an unknown key fails here, with the table's message
            with self._cond:
                self._msgs[key] = []
            self.node.subscribe(key, self._on_event)
        return self

    def _on_event(self, ev) -> None:
        with self._cond:
            self._msgs[ev.key].append(ev.msg)
            self._cond.notify_all()

    def received(self, key: str) -> list[Any]:
        """The messages of `key` so far (subscribing it if it was not)."""
        self.subscribe(key)
        with self._cond:
            return list(self._msgs[key])

    def wait_until(self, condition: Callable[[], Any], timeout_s: float = DEFAULT_TIMEOUT_S,
                   what: str | Callable[[], str] = "") -> Any:
        """Block until condition() is truthy, re-checked whenever a message arrives; its value.
        TimeoutError says `what` (or calls it for the state at the timeout)."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while True:
                value = condition()
                if value:
                    return value
                left = deadline - time.monotonic()
                if left <= 0:
                    said = what() if callable(what) else what
                    raise TimeoutError(f"not within {timeout_s:g} s: {said or 'the condition stayed false'}")
                # Not a pause: the wait ends as soon as a message arrives; the bound only lets a
                # condition over something other than messages (a file, a process) be re-read.
                self._cond.wait(min(left, 0.2))

    def wait_for(self, key: str, condition: Callable[[Any], Any] | None = None,
                 timeout_s: float = DEFAULT_TIMEOUT_S, *, after: int = 0) -> Any:
        """The first message of `key` (index >= after among those received) for which condition(msg)
        holds (any, without one); TimeoutError with how many came and the last one."""
        self.subscribe(key)

        def found():
            for msg in self._msgs[key][after:]:
                if condition is None or condition(msg):
                    return (msg,)
            return None

        def state() -> str:
            got = self._msgs[key][after:]
            tail = f"; the last one: {_short(got[-1])}" if got else ""
            return f"{len(got)} {key!r} messages came, none {'matching' if condition else 'at all'}{tail}"

        return self.wait_until(found, timeout_s, state)[0]

    def latest(self, key: str, timeout_s: float = DEFAULT_TIMEOUT_S) -> Any:
        """The newest message of `key`; waits for the first one. On a latched key (map, goal_pose,
        plan) that is the publisher's cached sample: a read of the current value."""
        self.wait_for(key, timeout_s=timeout_s)
        with self._cond:
            return self._msgs[key][-1]

    def count(self, key: str) -> int:
        self.subscribe(key)
        with self._cond:
            return len(self._msgs[key])

    # --- liveliness -----------------------------------------------------------------------------
    def wait_alive(self, *services: str, timeout_s: float = DEFAULT_TIMEOUT_S) -> None:
        """Block until each service holds its token wolfnav/alive/<service>."""
        missing = self.node.wait_for(services, timeout_s)
        if missing:
            raise TimeoutError(f"no liveliness token within {timeout_s:g} s from {', '.join(sorted(missing))}")

    def close(self) -> None:
        if self._own:
            self.node.close()

    def __enter__(self) -> "BusClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _short(msg: Any, limit: int = 200) -> str:
    text = repr(msg)
    return text if len(text) <= limit else text[:limit] + "..."
