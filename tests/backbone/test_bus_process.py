"""Real zenoh sessions in separate OS processes over loopback."""
import json
import threading
import time

import pytest

from wolfnav.schemas import codec
from wolfnav import topics
from wolfnav.bus.probe import sample_message
from tests.procs import spawn, stop, kill, wolfnav_cmd

pytestmark = pytest.mark.process

import subprocess, sys, os  # noqa: E402


def probe(args, endpoint, **kw):
    env = dict(os.environ, WOLFNAV_CONNECT=endpoint, PYTHONUNBUFFERED="1")
    env.pop("WOLFNAV_LISTEN", None)
    return subprocess.Popen([sys.executable, "-m", "wolfnav.bus.probe", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True, text=True, **kw)


def last_json(text: str) -> dict:
    return json.loads([line for line in text.splitlines() if line.startswith("{")][-1])


def test_two_processes_exchange_typed_messages_and_a_third_sees_every_key(router, bus):
    keys = list(topics.TOPICS)
    # The test process is the third: subscribed to ** it must see every key.
    seen: dict[str, int] = {}
    all_seen = threading.Event()
    watcher = bus("watcher", strict=False)

    def on_any(key, payload, recv_ns):
        if key.startswith("echo/"):
            return
        seen[key] = seen.get(key, 0) + 1
        if set(keys) <= set(seen):
            all_seen.set()

    watcher.subscribe_raw("**", on_any, history=False)
    # Process 2 decodes every table key and answers each valid message on echo/<key>.
    echo = probe(["echo"], router)
    got: dict[str, list] = {}
    got_all = threading.Event()

    def on_echo(key, payload, recv_ns):
        k = key[len("echo/"):]
        got.setdefault(k, []).append(codec.decode(topics.type_of(k), payload))
        if all(len(got.get(x, [])) >= 3 for x in keys):
            got_all.set()

    watcher.subscribe_raw("echo/**", on_echo, history=False)
    assert not watcher.wait_for(["probe-echo"], 15), "echo process never came alive"
    # Process 1 publishes three typed messages on every key.
    pub = probe(["pub", "--count", "3", *keys], router)
    out, err = pub.communicate(timeout=30)
    assert pub.returncode == 0, err
    assert got_all.wait(15), f"echo missing {[k for k in keys if len(got.get(k, [])) < 3]}"
    assert all_seen.wait(5), f"** subscriber missed {set(keys) - set(seen)}"
    for k in keys:
        assert codec.encode(topics.type_of(k), got[k][2]) == codec.encode(topics.type_of(k), sample_message(k, 2))
    stop(echo)


def test_sigkill_drops_liveliness_within_a_second(router, bus):
    watcher = bus("watcher", strict=False)
    events = []
    changed = threading.Event()

    def on_alive(service, alive):
        events.append((service, alive, time.monotonic()))
        changed.set()

    watcher.watch_alive(on_alive)
    holder = probe(["hold", "sim"], router)
    deadline = time.monotonic() + 15
    while not any(s == "sim" and a for s, a, _ in events) and time.monotonic() < deadline:
        changed.wait(0.1); changed.clear()
    assert any(s == "sim" and a for s, a, _ in events), "token never appeared"
    t_kill = time.monotonic()
    kill(holder)
    deadline = t_kill + 5
    while not any(s == "sim" and not a for s, a, _ in events) and time.monotonic() < deadline:
        changed.wait(0.05); changed.clear()
    gone = [t for s, a, t in events if s == "sim" and not a]
    assert gone, "token never disappeared"
    assert gone[0] - t_kill < 1.0


def test_garbage_on_every_key_leaves_the_receiver_running_and_publishing(router, bus):
    tester = bus("tester", strict=False)
    echoed = []
    echoed_ev = threading.Event()

    def on_echo(key, payload, recv_ns):
        echoed.append(key)
        echoed_ev.set()

    tester.subscribe_raw("echo/**", on_echo, history=False)
    echo = probe(["echo"], router)
    assert not tester.wait_for(["probe-echo"], 15)
    pubs = {k: tester.raw_publisher(k) for k in topics.TOPICS}
    for p in pubs.values():
        deadline = time.monotonic() + 5
        while not p.matching_status.matching and time.monotonic() < deadline:
            time.sleep(0.01)
    bad_nan = sample_message("cmd_vel", 0)
    bad_nan.twist.linear.x = float("nan")
    garbage = [b"", b"\xff" * 3, b"\x00\x01\x00\x00" + b"\xde\xad\xbe\xef" * 5,
               codec.encode("geometry_msgs/msg/TwistStamped", bad_nan)]
    for k, p in pubs.items():
        for g in garbage:
            p.put(g)
    # Still alive and still publishing: a valid message on each key comes back.
    for k, p in pubs.items():
        p.put(codec.encode(topics.type_of(k), sample_message(k, 1)))
    deadline = time.monotonic() + 15
    while len(set(echoed)) < len(pubs) and time.monotonic() < deadline:
        echoed_ev.wait(0.1); echoed_ev.clear()
    assert {f"echo/{k}" for k in pubs} <= set(echoed)
    assert echo.poll() is None
    assert stop(echo) == 0  # SIGINT: clean exit 0
    out = last_json(echo.stdout.read())
    for k in topics.TOPICS:
        assert out["dropped"].get(k, 0) >= 3, k  # every garbage payload counted (NaN one only fails on cmd_vel-shaped types)
        assert out["received"].get(k, 0) >= 1


def test_service_exits_zero_on_sigterm(router):
    import signal
    proc = spawn(["router", "--listen", "tcp/127.0.0.1:0"], router)
    # Wait until it logs that it routes (i.e. is up), then SIGTERM.
    line = proc.stderr.readline().decode()
    assert "routing" in line
    os.killpg(proc.pid, signal.SIGTERM)
    assert proc.wait(10) == 0


def test_sigusr1_dumps_every_thread_and_the_service_runs_on(router):
    import signal
    proc = spawn(["router", "--listen", "tcp/127.0.0.1:0"], router)
    assert "routing" in proc.stderr.readline().decode()
    os.kill(proc.pid, signal.SIGUSR1)
    dump = []
    while not any("most recent call first" in ln for ln in dump):
        dump.append(proc.stderr.readline().decode())
        assert dump[-1], "no stack dump before the end of the log"
    assert proc.poll() is None  # still running
    os.killpg(proc.pid, signal.SIGINT)
    assert proc.wait(10) == 0


def test_late_joiners_get_map_goal_and_plan_at_once(router, bus):
    from wolfnav.bus.probe import sample_message
    early = bus("launcher")
    goal = early.publisher("goal_pose")
    goal.put(sample_message("goal_pose", 1))
    mapper = bus("mapserver")
    mapper.publisher("map").put(sample_message("map", 2))
    planner = bus("planner")
    planner.publisher("plan").put(sample_message("plan", 3))
    # Published before anyone listened; a subscriber that joins now still gets each one.
    late = bus("viz")
    got = {}
    ev = threading.Event()
    for key in ("goal_pose", "map", "plan"):
        late.subscribe(key, lambda e: (got.__setitem__(e.key, e.msg), len(got) == 3 and ev.set()))
    assert ev.wait(10), f"late joiner got only {sorted(got)}"
    for key, i in (("goal_pose", 1), ("map", 2), ("plan", 3)):
        assert codec.encode(topics.type_of(key), got[key]) == codec.encode(topics.type_of(key), sample_message(key, i))


def test_refetch_asks_a_latched_keys_publisher_again_and_keeps_the_subscription_live(router, bus):
    """The planner's way out of a lost history query (bench run paper-dyn-5 seed 3 sat at
    `no_map` for 20 s): a fresh late-joiner subscriber gets the cached sample again, and later
    samples still arrive, once each."""
    from wolfnav.planner.node import Refetch
    mapper = bus("mapserver")
    pub = mapper.publisher("map")
    pub.put(sample_message("map", 1))
    late = bus("planner")
    late.subscribe("map")
    first = late.next_event(timeout_s=10)
    assert first is not None and first.key == "map"
    late.refetch("map")
    again = late.next_event(timeout_s=10)
    assert again is not None and again.key == "map"
    assert codec.encode(topics.type_of("map"), again.msg) == codec.encode(topics.type_of("map"), first.msg)
    pub.put(sample_message("map", 2))
    live = late.next_event(timeout_s=10)
    assert live is not None
    assert codec.encode(topics.type_of("map"), live.msg) == codec.encode(topics.type_of("map"), sample_message("map", 2))
    assert late.next_event(timeout_s=1.0) is None, "a later sample came twice: the old subscriber is still there"
    r = Refetch((1.0, 2.0))
    assert [r.due(True, t) for t in (0.0, 0.9, 1.0, 2.9, 3.0, 4.9, 5.0)] == [False, False, True, False, True, False, True]
    assert not r.due(False, 6.0) and not r.due(True, 6.5) and not r.due(True, 7.4) and r.due(True, 7.5)  # reset once it came


def test_payloads_that_decode_but_fail_the_semantic_checks_are_dropped_and_counted(router, bus):
    """Issue 18: well-formed CDR whose content is wrong never reaches a service's logic; it is
    counted per key with the undecodable ones (wolfnav.schemas.validate)."""
    from wolfnav.schemas import messages as m

    tester = bus("tester", strict=False)
    echoed = []
    echoed_ev = threading.Event()

    def on_echo(key, payload, recv_ns):
        echoed.append(key[len("echo/"):])
        echoed_ev.set()

    tester.subscribe_raw("echo/**", on_echo, history=False)
    echo = probe(["echo"], router)
    assert not tester.wait_for(["probe-echo"], 15)
    grid = sample_message("map", 0)
    grid.info.width += 1  # item 1: width x height is not the data's size
    far_scan = sample_message("scan", 0)
    far_scan.angle_max = 1.0  # not where angle_min and the increments put the last beam
    bad = {
        "map": grid,
        "plan": m.path(0.0, [[0, 0], [1e9, 0], [10, 10]]),  # item 2
        "goal_pose": m.pose_stamped(0.0, 5e4, 0.0),
        "odom": m.odometry(0.0, 1.0, 2.0, 0.0, 1e4, 0.0),
        "cmd_vel": m.twist_stamped(0.0, 0.5, 1e5),
        "scan": far_scan,
    }
    pubs = {k: tester.raw_publisher(k) for k in bad}
    for p in pubs.values():
        deadline = time.monotonic() + 5
        while not p.matching_status.matching and time.monotonic() < deadline:
            time.sleep(0.01)
    for k, msg in bad.items():
        pubs[k].put(codec.encode(topics.type_of(k), msg))
    for k in bad:  # then a good one each, so that we know the bad ones have been through
        pubs[k].put(codec.encode(topics.type_of(k), sample_message(k, 1)))
    deadline = time.monotonic() + 15
    while not set(bad) <= set(echoed) and time.monotonic() < deadline:
        echoed_ev.wait(0.1); echoed_ev.clear()
    assert set(bad) <= set(echoed)
    assert stop(echo) == 0
    out = last_json(echo.stdout.read())
    for k in bad:
        assert echoed.count(k) == 1, k  # only the good one came back
        assert out["dropped"].get(k, 0) == 1 and out["received"].get(k, 0) == 1, (k, out)


def test_cmd_vel_of_the_other_type_is_dropped_and_said_once(router, bus, caplog):
    """--cmd-vel-type: a sim taking TwistStamped drops a controller's plain Twists (they differ in
    length, so none is misread as a command) and says why once; one taking Twist gets them."""
    import logging

    from wolfnav.bus import BusOptions, Node
    from wolfnav.schemas import messages as m

    stamped = bus("sim")
    plain = Node("sim", BusOptions(connect=[router], cmd_vel_type="twist"), token=False)
    controller = Node("controller", BusOptions(connect=[router], cmd_vel_type="twist"), token=False)
    try:
        stamped.subscribe("cmd_vel")
        plain.subscribe("cmd_vel")
        pub = controller.publisher("cmd_vel")
        assert pub.typename == "geometry_msgs/msg/Twist" and pub.wait_matched(5.0)
        with caplog.at_level(logging.WARNING, logger="wolfnav.bus"):
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline and (stamped.dropped["cmd_vel"] < 3 or plain.received["cmd_vel"] < 3):
                pub.put(m.twist(0.4, 0.1))
                time.sleep(0.05)
        assert stamped.dropped["cmd_vel"] >= 3 and stamped.received["cmd_vel"] == 0
        said = [r.getMessage() for r in caplog.records if "carries geometry_msgs/msg/Twist" in r.getMessage()]
        assert len(said) == 1 and "--cmd-vel-type" in said[0], said
        event = plain.next_event(1.0)
        assert event.key == "cmd_vel" and (event.msg.linear.x, event.msg.angular.z) == (0.4, 0.1)
    finally:
        plain.close()
        controller.close()
