"""A service's one zenoh session: typed publishers and subscribers over the codec, liveliness,
clean shutdown on SIGINT/SIGTERM.

Transport and logic stay apart (the dora-rs seam): subscriber callbacks only decode and queue;
the service's loop takes `Event`s from `node.next_event()` and hands them to its handler, so a
test or a replay can feed the same handler recorded events without any zenoh.

Bad payloads (garbage, truncated, wrong type, NaN/inf where a value must be finite, or failing
the semantic checks of wolfnav.schemas.validate: sizes, ranges, positions within the world limit)
are dropped, counted per key in `node.dropped`, and logged at most once a second per key. They
never raise into the service.

A service loop hands each event to its handler inside `with node.guard(event.key):`, so that an
exception from the handler for one message (a bug, or input no check foresaw) is logged with the
key and the traceback (at most once a second per key), counted in `node.handler_errors[key]`, and
that message dropped: the loop goes on with the next one.

A key that may carry one of several types (cmd_vel: TwistStamped or Twist, `--cmd-vel-type`) is
typed by the node's BusOptions. A payload of the other type is dropped like any bad payload, and
said once in one plain line (both services need the same --cmd-vel-type), since a
mismatch drops every command rather than one.
"""
from __future__ import annotations

import logging
import queue
import threading
import time
from collections import Counter
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Iterator

import zenoh
import zenoh.ext as zext

from wolfnav.schemas import codec, validate
from wolfnav import topics
from wolfnav.bus.config import BusOptions
from wolfnav.bus.discovery import Discovery, for_mode
from wolfnav.bus.stopsignal import on_stop_signals

log = logging.getLogger("wolfnav.bus")

ALIVE_PREFIX = "wolfnav/alive"


def alive_key(service: str, namespace: str = "") -> str:
    key = f"{ALIVE_PREFIX}/{service}"
    return f"{namespace}/{key}" if namespace else key


@dataclass
class Event:
    """One received message: its bus key (without namespace), the decoded message, arrival time."""

    key: str
    msg: Any
    received_ns: int  # time.monotonic_ns() at arrival, for latency measurements only


_WAKE = Event("", None, 0)  # queued by Node.wake: no message, only the end of a wait


class _RateLimitedLog:
    def __init__(self, period_s: float = 1.0):
        self.period_s = period_s
        self._last: dict[str, float] = {}

    def __call__(self, key: str, text: str) -> None:
        now = time.monotonic()
        if now - self._last.get(key, -1e9) >= self.period_s:
            self._last[key] = now
            log.warning(text)


class TypedPublisher:
    def __init__(self, node: "Node", key: str, pub, typename: str):
        self.node, self.key, self._pub, self.typename = node, key, pub, typename
        self.count = 0

    def put(self, msg: Any) -> None:
        self.put_bytes(codec.encode(self.typename, msg))

    def put_bytes(self, payload: bytes) -> None:
        self._pub.put(payload, attachment=self.node.graph.attachment(self.key))
        self.count += 1

    def wait_matched(self, timeout_s: float = 5.0) -> bool:
        """Block until some subscriber matches this key (plain publishers only; latched ones
        need not wait, their cache serves late joiners). Returns whether one did."""
        if not hasattr(self._pub, "matching_status"):
            return True
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self._pub.matching_status.matching:
                return True
            time.sleep(0.005)
        return False


class _AttachingPublisher:
    """A raw publisher whose every put carries the discovery mode's attachment (rmw_zenoh's)."""

    def __init__(self, pub, graph: Discovery, key: str):
        self._pub, self._graph, self._key = pub, graph, key

    def put(self, payload, **kw) -> None:
        kw.setdefault("attachment", self._graph.attachment(self._key))
        self._pub.put(payload, **kw)

    def __getattr__(self, name: str):
        return getattr(self._pub, name)


class Node:
    """One service on the bus.

    `service` names it for liveliness (`wolfnav/alive/<service>`) and for the topic table's
    publish/subscribe rules. `strict=False` lets tools (replay, tests) use any table key.
    """

    def __init__(self, service: str, options: BusOptions | None = None, *, strict: bool = True,
                 default_mode: str = "peer", token: bool = True, queue_size: int = 10000,
                 stop: threading.Event | None = None):
        self.service = service
        self.options = options or BusOptions()
        self.namespace = self.options.namespace
        self.strict = strict
        self.dropped: Counter[str] = Counter()
        self.received: Counter[str] = Counter()
        self.handler_errors: Counter[str] = Counter()  # per key: handler or callback exceptions
        self.stop = stop if stop is not None else threading.Event()  # set by a signal watcher the caller installed
        self.stop_check = lambda: None  # run_service's poll of the launcher's stop pipe (bus/service.py)
        self.wake_hooks: list[Callable[[], None]] = []  # wake() calls these too: a loop's own queue (bus/inbox.py)
        self._warn = _RateLimitedLog()
        self._events: "queue.Queue[Event]" = queue.Queue(maxsize=queue_size)
        self._entities: list[Any] = []
        self._subscribers: dict[str, tuple[Any, Callable]] = {}  # key -> (subscriber, its callback): refetch
        self.session = zenoh.open(self.options.zenoh_config_object(default_mode))
        # How ROS 2 sees this service (--ros-discovery): its keys, tokens and attachments.
        self.graph = for_mode(self.options.ros_discovery, self.session, service, self.namespace,
                              self.options.ros_domain_id)
        self._token = None
        self._closed = False
        self._told_other_type: set[str] = set()
        if token:
            self.declare_alive()

    def declare_alive(self) -> None:
        """Declare the liveliness token wolfnav/alive/<service> (once; later calls do nothing).

        A node built with token=False calls this once it has declared its subscribers, so that
        whoever waits on the token (the launcher's readiness, a lockstep sim's --hold-for) knows
        it is listening, not just connected."""
        if self._token is None and not self._closed:
            self._token = self.session.liveliness().declare_token(alive_key(self.service, self.namespace))

    def key_type(self, key: str) -> str:
        """The type `key` carries on this bus (cmd_vel: as --cmd-vel-type says)."""
        return topics.type_of(key, self.options.cmd_vel_type)

    def wait_stopped(self, poll_s: float = 0.2) -> None:
        """Block until `stop` is set (SIGINT/SIGTERM or close()).

        Polls rather than blocking in one lock wait, so the main thread keeps running bytecode
        and any other Python signal handler (or KeyboardInterrupt) is served within poll_s."""
        while not self.stop.wait(poll_s):
            pass

    # --- keys ---------------------------------------------------------------------------------
    def full_key(self, key: str) -> str:
        """Where `key`'s messages travel: the bare key, or rmw_zenoh's key in that mode."""
        return self.graph.data_key(key, self.key_type(key) if key in topics.TOPICS else None)

    def bare_key(self, full: str) -> str:
        return self.graph.bare_key(full)

    def _check(self, key: str, role: str) -> topics.Topic:
        t = topics.topic(key)
        allowed = t.publishers if role == "publish" else t.subscribers
        if self.strict and self.service not in allowed:
            raise PermissionError(f"{self.service} does not {role} {key!r} in services/topics.py")
        return t

    # --- publishing ---------------------------------------------------------------------------
    def publisher(self, key: str) -> TypedPublisher:
        """A publisher for a table key; latched keys keep their last sample for late joiners."""
        t = self._check(key, "publish")
        typename = self.key_type(key)
        pub = self.graph.declare_publisher(key, typename, t.latched) or \
            self.session.declare_publisher(self.graph.data_key(key, typename))
        self._entities.append(pub)
        return TypedPublisher(self, key, pub, typename)

    def raw_publisher(self, key: str, latched: bool = False, express: bool = False, block: bool = False,
                      typename: str | None = None):
        """An untyped publisher for any key (replay of unknown keys, garbage tests). block: wait for
        room in full queues instead of zenoh's default of dropping (bursts that must all arrive).
        `typename` (default: the table's, if the key is in it) places and announces it for ROS 2."""
        typename = typename or (self.key_type(key) if key in topics.TOPICS else None)
        pub = self.graph.declare_publisher(key, typename, latched)
        if pub is None:
            cc = zenoh.CongestionControl.BLOCK if block else zenoh.CongestionControl.DROP
            pub = self.session.declare_publisher(self.graph.data_key(key, typename), express=express,
                                                 congestion_control=cc)
        self._entities.append(pub)
        return _AttachingPublisher(pub, self.graph, key) if self.graph.attaches(key) else pub

    # --- subscribing --------------------------------------------------------------------------
    def subscribe(self, key: str, callback: Callable[[Event], None] | None = None) -> None:
        """Decode `key` with its table type; events go to `callback` (in zenoh's thread) or the queue."""
        t = self._check(key, "subscribe")
        typename = self.key_type(key)
        others = [o for o in t.types if o != typename]
        deliver = callback or self._enqueue

        def on_sample(sample: zenoh.Sample) -> None:
            now = time.monotonic_ns()
            data = sample.payload.to_bytes()
            try:
                msg = validate.decode(typename, data)
            except codec.DecodeError as exc:
                self.note_dropped(key, "a bad payload", str(exc))
                if others:
                    self._tell_other_type(key, typename, others, data)
                return
            self.received[key] += 1
            try:
                deliver(Event(key, msg, now))
            except Exception:  # a callback bug must not kill zenoh's thread or the service
                self.handler_errors[key] += 1
                self._warn(key + "#cb", f"{self.service}: callback for {key!r} raised:\n" + _tb())

        sub = self.graph.declare_subscriber(key, typename, on_sample, t.latched)
        self._entities.append(sub)
        self._subscribers[key] = (sub, on_sample)

    def refetch(self, key: str) -> None:
        """Ask a latched key's publishers for their cached sample again: a fresh late-joiner
        subscriber in place of the first (subscribe(key) must have come first).

        A late joiner's first history query can go out before its session has learnt of the
        publisher's cache (zenoh routes a query by the queryables it knows), and then the sample
        published once (the map) never comes; a service that waits on such a key calls this
        with a back-off. The new subscriber is declared before the old one goes, so nothing is
        lost; a sample may come twice (handlers keep the latched keys' signatures)."""
        old, on_sample = self._subscribers[key]
        t = topics.TOPICS[key]
        new = self.graph.declare_subscriber(key, self.key_type(key), on_sample, t.latched, announce=False)
        self._entities[self._entities.index(old)] = new
        self._subscribers[key] = (new, on_sample)
        old.undeclare()

    def subscribe_raw(self, keyexpr: str, callback: Callable[[str, bytes, int], None], history: bool = True) -> None:
        """Raw payloads of every key matching `keyexpr` (below the namespace): callback(key, bytes, recv_ns).

        With `history`, late-joiner caches (map, goal_pose, plan) are fetched too.
        """
        def on_sample(sample: zenoh.Sample) -> None:
            if sample.kind != zenoh.SampleKind.PUT:
                return
            try:
                callback(self.bare_key(str(sample.key_expr)), sample.payload.to_bytes(), time.monotonic_ns())
            except Exception:
                self.handler_errors["raw"] += 1
                self._warn("raw#cb", f"{self.service}: raw callback raised:\n" + _tb())

        self._declare(self.graph.raw_keyexpr(keyexpr), on_sample, history=history)

    def _tell_other_type(self, key: str, typename: str, others: list[str], data: bytes) -> None:
        """Once per key: the dropped payload is the key's other type (a --cmd-vel-type mismatch)."""
        if key in self._told_other_type:
            return
        for other in others:
            try:
                codec.decode(other, data, check_finite=False)
            except codec.DecodeError:
                continue
            self._told_other_type.add(key)
            word = {v: k for k, v in topics.CMD_VEL_TYPES.items()}
            log.warning("%s: %r carries %s but this service takes %s (--cmd-vel-type %s): every such message "
                        "is dropped; give the publisher and this service the same --cmd-vel-type",
                        self.service, key, other, typename, word.get(typename, typename))
            return

    def _declare(self, full: str, on_sample, history: bool) -> None:
        if history:
            sub = zext.declare_advanced_subscriber(
                self.session, full, on_sample,
                history=zext.HistoryConfig(detect_late_publishers=True))
        else:
            sub = self.session.declare_subscriber(full, on_sample)
        self._entities.append(sub)

    def note_dropped(self, key: str, what: str, why: str = "", count_as: str | None = None) -> None:
        """Count a message on `key` that the service will not handle (under `count_as`, default
        the key) and log what and why, at most once a second per counter."""
        name = count_as or key
        self.dropped[name] += 1
        self._warn(name, f"{self.service}: dropped {what} on {key!r} ({self.dropped[name]} so far)"
                   + (f": {why}" if why else ""))

    def has_queued(self, key: str) -> bool:
        """Whether an event of `key` waits in the queue (a newer one than those being handled)."""
        with self._events.mutex:
            return any(e.key == key for e in self._events.queue)

    @contextmanager
    def guard(self, key: str) -> Iterator[None]:
        """Run one message's handling; an exception is logged with `key`, counted, and swallowed."""
        try:
            yield
        except Exception:
            self.handler_errors[key] += 1
            self._warn(key + "#handler", f"{self.service}: handling a message on {key!r} raised "
                                         f"({self.handler_errors[key]} so far); the message is dropped:\n" + _tb())

    def _enqueue(self, event: Event) -> None:
        try:
            self._events.put_nowait(event)
        except queue.Full:
            self.dropped[event.key + "#overflow"] += 1
            self._warn("overflow", f"{self.service}: event queue full, dropping {event.key}")

    def next_event(self, timeout_s: float | None = None) -> Event | None:
        """The next queued event, or None on timeout or once stopping (at once after `wake()`)."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not self.stop.is_set():
            self.stop_check()
            wait = 0.1 if deadline is None else min(0.1, deadline - time.monotonic())
            if wait <= 0:
                return None
            try:
                event = self._events.get(timeout=wait)
            except queue.Empty:
                continue
            if event is not _WAKE:
                return event
        return None

    def wake(self) -> None:
        """End a `next_event` wait now (called once `stop` is set, so a stopping service does not
        sit out the rest of its poll), and a wait on any queue of the loop's in `wake_hooks`."""
        try:
            self._events.put_nowait(_WAKE)
        except queue.Full:  # a full queue wakes the reader anyway
            pass
        for hook in self.wake_hooks:
            hook()

    def drain(self) -> list[Event]:
        out = []
        while True:
            try:
                event = self._events.get_nowait()
            except queue.Empty:
                return out
            if event is not _WAKE:
                out.append(event)

    # --- liveliness ---------------------------------------------------------------------------
    def watch_alive(self, callback: Callable[[str, bool], None]) -> None:
        """callback(service, alive) as tokens appear and vanish (current ones reported first)."""
        prefix = alive_key("", self.namespace)

        def on_sample(sample: zenoh.Sample) -> None:
            service = str(sample.key_expr)[len(prefix):]
            callback(service, sample.kind == zenoh.SampleKind.PUT)

        sub = self.session.liveliness().declare_subscriber(prefix + "*", on_sample, history=True)
        self._entities.append(sub)

    def alive_services(self, timeout_s: float = 1.0) -> set[str]:
        prefix = alive_key("", self.namespace)
        found = set()
        for reply in self.session.liveliness().get(prefix + "*", timeout=timeout_s):
            if reply.ok is not None:
                found.add(str(reply.ok.key_expr)[len(prefix):])
        return found

    def wait_for(self, services: Iterable[str], timeout_s: float = 10.0) -> set[str]:
        """Block until every service holds its token; returns those still missing at the timeout."""
        want = set(services)
        seen: set[str] = set()
        changed = threading.Event()

        def on_alive(service: str, alive: bool) -> None:
            (seen.add if alive else seen.discard)(service)
            changed.set()

        self.watch_alive(on_alive)
        deadline = time.monotonic() + timeout_s
        while not want <= seen and time.monotonic() < deadline and not self.stop.is_set():
            changed.wait(0.05)
            changed.clear()
        return want - seen

    # --- life cycle ---------------------------------------------------------------------------
    def install_signal_handlers(self) -> None:
        """SIGINT/SIGTERM set `stop` (from a watcher thread, see stopsignal); the service loop
        returns and the node closes cleanly."""
        def on_stop(signum: int) -> None:
            self.stop.set()
            self.wake()
        on_stop_signals(on_stop)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.stop.set()
        for ent in reversed(self._entities):
            try:
                ent.undeclare()
            except Exception:
                pass
        self.graph.close()
        if self._token is not None:
            try:
                self._token.undeclare()
            except Exception:
                pass
        self.session.close()

    def __enter__(self) -> "Node":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _tb() -> str:
    import traceback
    return traceback.format_exc(limit=5)
