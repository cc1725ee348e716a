"""End to end: `wolfnav run` spawning every service as a real process, headless, lockstep unless said."""
import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path
from typing import NamedTuple

import pytest
from mcap.reader import make_reader

from wolfnav.schemas import codec
from wolfnav.schemas.messages import tf_message, to_sec, transform_stamped
from wolfnav.world.scenario import list_scenarios, load_scenario
from wolfnav import topics
from wolfnav.bus import rosgraph as rg
from wolfnav.bus.discovery import type_hash
from tests.procs import REPO, communicate_all, wolfnav_cmd
from tests.rosside import RosSide, bridge_graph, bridge_routes, expected, rmw_entities, rmw_graph

pytestmark = pytest.mark.process

EXPECTED_TOPICS = {"/clock", "/odom", "/scan", "/cmd_vel", "/map", "/goal_pose", "/plan", "/local_plan",
                   "/sim/obstacles", "/sim/status", "/planner/status", "/controller/status", "/tf", "/tf_static"}


def run(*args, tmp_path: Path, name="run", wait=True, timeout=300):
    log = tmp_path / f"{name}.mcap"
    cmd = wolfnav_cmd("run", *args, "--json", "--quiet", "--record", str(log), "--service-logs", str(tmp_path / f"{name}.services"))
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    if not wait:
        return proc, log
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err, log


def run_together(*runs: tuple, tmp_path: Path, timeout=300) -> list[tuple]:
    """Each of `runs` (run()'s args, name) started at once, then all waited for: run()'s results.
    For lockstep runs that must agree: their outcome may not depend on a neighbour's load, and
    two at once keep both cores busy (a lockstep run mostly waits on one service at a time)."""
    started = [run(*args, tmp_path=tmp_path, name=name, wait=False) for args, name in runs]
    done = communicate_all([proc for proc, _ in started], timeout)
    return [(code, out, err, log) for (code, out, err), (_, log) in zip(done, started)]


def summary(out: str) -> dict:
    return json.loads(out.strip().splitlines()[-1])


def why(s: dict, err: str, log: Path) -> str:
    """What a failed run's assertion shows: the summary, the launcher's stderr, and for a recording
    left unfinished its recorder's own log (its stacks and signal state when it would not stop)."""
    text = f"{s}\n--- launcher stderr ---\n{err[-2000:]}"
    if s.get("unfinished_recordings") or "recorder" in (s.get("restarts") or {}):
        rec_log = Path(log).with_suffix(".services") / "recorder.log"
        if rec_log.exists():
            text += f"\n--- {rec_log} ---\n" + "\n".join(rec_log.read_text(errors="replace").splitlines()[-80:])
    return text


def read_log(path: Path):
    """[(topic, log_time, data)] of a finished or recovered MCAP, in file order."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        return [(ch.topic, msg.log_time, msg.data) for _, ch, msg in reader.iter_messages(log_time_order=False)]


def wait_state(services_dir: Path, timeout=60) -> dict:
    deadline = time.monotonic() + timeout
    path = services_dir / "run.json"
    while time.monotonic() < deadline:
        if path.exists():
            return json.loads(path.read_text())
        time.sleep(0.05)
    raise TimeoutError("launcher never wrote run.json")


class SimClock:
    """Follows sim/status on a running launcher's bus: wait until sim time passes a mark."""

    def __init__(self, endpoint):
        from wolfnav.bus import BusOptions, Node
        self.node = Node("test-watch", BusOptions(connect=[endpoint]), strict=False)
        self.t = 0.0
        self.watchdog_seen = False
        self.changed = threading.Event()

        def on_status(ev):
            self.t = to_sec(ev.msg.header.stamp)
            self.watchdog_seen |= bool(ev.msg.watchdog_active)
            self.changed.set()
        self.node.subscribe_raw("sim/status", lambda k, p, t: on_status(
            type("E", (), {"msg": codec.decode(topics.type_of("sim/status"), p)})), history=False)

    def wait_until(self, t_s, timeout=120):
        deadline = time.monotonic() + timeout
        while self.t < t_s and time.monotonic() < deadline:
            self.changed.wait(0.1)
            self.changed.clear()
        assert self.t >= t_s, f"sim time stuck at {self.t}"

    def close(self):
        self.node.close()


class WatchedRun(NamedTuple):
    """A finished run (indexed as run()'s result) and what a ROS 2 graph saw of it."""
    code: int
    out: str
    err: str
    log: Path
    services: frozenset[str]  # every service process of the run, the launcher too
    tokens: frozenset[str]    # every ROS 2 liveliness token announced while it ran


def watched_run(*args, tmp_path: Path, name: str) -> WatchedRun:
    """`run`, with a plain zenoh session on the run's router from the moment it names its endpoint:
    the services are up and stay so until the end, and the session's history query finds their tokens."""
    proc, log = run(*args, tmp_path=tmp_path, name=name, wait=False)
    try:
        state = wait_state(tmp_path / f"{name}.services")
        ros = RosSide(state["endpoint"])
        try:
            out, err = proc.communicate(timeout=300)
        finally:
            ros.close()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return WatchedRun(proc.returncode, out, err, log, frozenset(state["pids"]) | {"launcher"}, frozenset(ros.seen))


@pytest.fixture(scope="module")
def paper_s2(tmp_path_factory):
    """paper-s2 at --rate 0 by --ros-discovery mode ("default": no option), each run once for the
    module and only when a test asks: the packaged-scenario test's run is the default run that the
    rmw_zenoh run must equal, and both are the runs whose ROS 2 graphs are checked."""
    runs: dict[str, WatchedRun] = {}

    def get(mode: str) -> WatchedRun:
        if mode not in runs:
            extra = [] if mode == "default" else ["--ros-discovery", mode]
            runs[mode] = watched_run("paper-s2", "--rate", "0", *extra, tmp_path=tmp_path_factory.mktemp(mode), name=mode)
        return runs[mode]
    return get


@pytest.mark.parametrize("scenario", [name for name, _ in list_scenarios()])
def test_every_packaged_scenario_reaches_the_goal_without_collision(scenario, tmp_path, paper_s2):
    extra = []
    if scenario == "paper-s1":  # this one's run also takes a parameters file (docs/interfaces.md §8)
        (tmp_path / "params.yaml").write_text("planner:\n  ros__parameters:\n    iterations: 80\n")
        extra = ["--params", str(tmp_path / "params.yaml")]
    if scenario == "paper-s2":
        code, out, err, log = paper_s2("default")[:4]
    else:
        code, out, err, log = run(scenario, "--rate", "0", *extra, tmp_path=tmp_path)
    s = summary(out)
    assert code == 0 and s["reached"], why(s, err, log)
    assert not s["restarts"], why(s, err, log)  # the log read below is then one whole file
    assert s["collisions"] == 0
    assert s["path_length_m"] > 0 and s["min_clearance_m"] > 0
    msgs = read_log(log)
    assert EXPECTED_TOPICS <= {t for t, _, _ in msgs}
    # Complete: the recorder wrote every message it received (its counts sit in the file's metadata).
    with open(log, "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    counts = [v for k, v in meta.items() if "count" in k]
    assert counts, f"no counts metadata in {list(meta)}"
    # the resolved parameters: every section, the file's value where it gave one
    resolved = meta["wolfnav"]["params"]
    assert "controller:\n  ros__parameters:\n" in resolved and "radius_m: " in resolved
    assert ("iterations: 80  #" if extra else "iterations: 100  #") in resolved


def _odom_sequence(log):
    """Odometry payloads from the first tick of motion on (lockstep republishes t = 0 while waiting),
    repeats dropped, and whether the recording had to be recovered (a recorder that was SIGKILLed at the end)."""
    from wolfnav.logs.reader import read_log as read_recording
    rec = read_recording(log, keys=["odom"])
    seq = [m.data for m in rec.messages]
    decoded = [codec.decode("nav_msgs/msg/Odometry", d) for d in seq]
    first = next(i for i, m in enumerate(decoded) if to_sec(m.header.stamp) > 0)
    # a stopped lockstep sim republishes its last state while it waits (after a contact, until the
    # launcher stops it: a wall-clock-dependent number of copies); keep one of each
    seq = seq[first:]
    return [d for i, d in enumerate(seq) if i == 0 or d != seq[i - 1]], rec.recovered


REFETCH_LINE = "asking the map's publishers for it again"  # wolfnav.planner.node's warning


def _comparable(log) -> tuple[float, dict[str, list]]:
    """The run's last sim tick, and every topic's messages before it in a form two lockstep runs
    must share: repeats dropped (a waiting lockstep sim republishes its state a wall-clock-dependent
    number of times), the planner's own wall-clock timing taken out, and the map server's start-up
    rosout line and the planner's waiting words (no_map, no_pose: which of map, goal and odom came
    first; its warning when the map is a second late and it asks for it again) left out, races in any run (rosout is not latched: the recorder may not listen yet). The sim's own t = 0 state (republished while it waits for the first command,
    its watchdog flag depending on how long that took) and what answers the last tick (racing the
    launcher's stop) are left out too."""
    import re
    items: list[tuple[str, float | None, object]] = []
    with open(log, "rb") as f:
        for schema, ch, msg in make_reader(f).iter_messages(log_time_order=False):
            d = codec.decode(schema.name, msg.data)
            # rcl_interfaces/Log has its stamp at the top, not in a header
            stamp = to_sec(d.header.stamp) if hasattr(d, "header") else to_sec(d.stamp) if hasattr(d, "stamp") else None
            item = msg.data
            if ch.topic in ("/planner/status", "/rosout"):
                text = re.sub(r"\d+ ms", "_ ms", d.reason if ch.topic == "/planner/status" else d.msg)
                if (ch.topic == "/rosout" and (d.name == "mapserver" or REFETCH_LINE in d.msg)) or \
                        (ch.topic == "/planner/status" and d.status in ("no_map", "no_pose")):
                    continue
                item = (d.status, d.plan_id, d.length_m, text) if ch.topic == "/planner/status" else (d.name, text)
            items.append((ch.topic, stamp, item))
    end = max(stamp for topic, stamp, _ in items if topic == "/sim/status")
    out: dict[str, list] = {}
    for topic, stamp, item in items:
        sim_state_at_0 = stamp == 0 and topic != "/rosout" and "sim" in getattr(topics.TOPICS.get(topic[1:]), "publishers", ())
        if stamp is not None and (stamp >= end or sim_state_at_0):
            continue
        seq = out.setdefault(topic, [])
        if not seq or seq[-1] != item:
            seq.append(item)
    return end, out


def assert_same_run(a, b) -> None:
    """Two lockstep runs (run()'s results) went the same way: exit status, summary (but the log's
    name), odometry, and every topic's messages as _comparable leaves them."""
    assert a[0] == b[0], (a[2][-1500:], b[2][-1500:])
    sa, sb = summary(a[1]), summary(b[1])
    assert {k: v for k, v in sa.items() if k != "log"} == {k: v for k, v in sb.items() if k != "log"}
    (oa, cut_a), (ob, cut_b) = _odom_sequence(a[3]), _odom_sequence(b[3])
    assert len(oa) > 100 and len(ob) > 100
    if cut_a or cut_b:
        # seen once in CI: a recorder that did not act on SIGINT within 10 s was killed, its last
        # chunk (< 0.5 s) lost; the runs' summaries above are still compared whole
        import warnings
        warnings.warn(f"a recording was recovered (a: {cut_a}, b: {cut_b}); comparing the common part\n"
                      + a[2][-1500:] + b[2][-1500:])
        n = min(len(oa), len(ob))
        assert n >= 0.9 * max(len(oa), len(ob))
        oa, ob = oa[:n], ob[:n]
    assert oa == ob
    if not (cut_a or cut_b):
        (end_a, ma), (end_b, mb) = _comparable(a[3]), _comparable(b[3])
        assert end_a == end_b and sorted(ma) == sorted(mb)
        assert {t: len(v) for t, v in ma.items()} == {t: len(v) for t, v in mb.items()}
        assert ma == mb


def test_same_seed_gives_identical_odom_sequences(tmp_path):
    """Lockstep determinism whatever the outcome: paper-dyn-2 at seed 5 ends in a contact with a
    mover (obstacle 9) at t = 17.0 s, after a recovery and a replan, and does so identically every time. The second run speaks
    rmw_zenoh_cpp's keys and attachments (--ros-discovery rmw_zenoh) and must not differ: the same
    topics recorded under their ROS names, the same payloads."""
    a, b = run_together((("paper-dyn-2", "--rate", "0", "--seed", "5"), "a"),
                        (("paper-dyn-2", "--rate", "0", "--seed", "5", "--ros-discovery", "rmw_zenoh"), "b"),
                        tmp_path=tmp_path)
    assert a[0] in (0, 1), a[2][-1500:]
    assert_same_run(a, b)


def goal_miss_m(odom: list, scenario: str) -> float:
    """How far the last recorded ground-truth pose is from the scenario's goal."""
    goal, end = load_scenario(scenario).robot.goal, odom[-1].pose.pose.position
    return math.hypot(end.x - goal[0], end.y - goal[1])


def test_paper_s2_over_rmw_zenoh_reaches_the_goal_and_records_as_the_default_run(paper_s2):
    """Issue 16's acceptance: `wolfnav run paper-s2 --rate 0 --ros-discovery rmw_zenoh` reaches the
    goal, and its recording equals the default run's message for message: the same topics (under
    their ROS names), the same payloads, but what races in any lockstep run (_comparable)."""
    default, native = paper_s2("default"), paper_s2("rmw_zenoh")
    tolerance = load_scenario("paper-s2").robot.goal_tolerance_m
    for r in (default, native):
        s = summary(r.out)
        assert r.code == 0 and s["reached"] and s["collisions"] == 0, (s, r.err[-2000:])
        odom = [codec.decode("nav_msgs/msg/Odometry", d) for t, _, d in read_log(r.log) if t == "/odom"]
        assert goal_miss_m(odom, "paper-s2") <= tolerance
    assert EXPECTED_TOPICS <= {t for t, _, _ in read_log(native.log)}
    assert_same_run(default, native)


@pytest.mark.parametrize("mode", ["default", "rmw_zenoh"])
def test_ros_2_sees_every_service_of_a_run_as_the_topic_table_gives_it(paper_s2, mode):
    """Issue 16's acceptance: from a plain zenoh session on the run's router, every wolfnav entity
    decodes the way zenoh-bridge-ros2dds (the default mode) or rmw_zenoh_cpp reads it, and each
    service announces exactly the endpoints services/topics.py gives it: kind, topic, type, QoS."""
    r = paper_s2(mode)
    assert r.code == 0, r.err[-2000:]
    want = {s: expected(s) for s in r.services}
    if mode == "default":
        assert not rmw_entities(r.tokens), "the default mode announced rmw_zenoh entities"
        # the recorder's `**` is raw: nothing to announce, no route of its own
        got, exp = bridge_graph(r.tokens), Counter(frozenset(e) for e in want.values() if e)
        assert got == exp, f"sessions announcing other routes: {list(got - exp)}; missing: {list(exp - got)}"
        hashed = bridge_routes(r.tokens)
    else:
        assert not bridge_routes(r.tokens), "rmw_zenoh mode announced bridge routes"
        assert rmw_graph(r.tokens) == {rg.node_name(s): e for s, e in want.items()}
        entities = rmw_entities(r.tokens)
        assert {(e.domain, e.enclave, e.namespace) for e in entities} == {(0, "/", "/")}
        assert len({(e.zid, e.eid) for e in entities}) == len(entities), "an entity id used twice in a node"
        hashed = [e for e in entities if e.kind != rg.NODE]
    assert all(x.type_hash == type_hash(x.type) for x in hashed)


def kill_mid_run(tmp_path, service, at_s, rate, scenario="paper-s1"):
    """Start a run, SIGKILL `service` once sim time passes at_s, let the run finish.

    `rate` is not lockstep (0), where time would hold for the dead service; 2 (twice real time)
    keeps the wall clock short where the robot waits for the restarted service anyway. Static
    scenarios: these runs follow the wall clock, where a loaded machine (CI) delays commands, and
    whether that ends in a contact then depends on where a mover happens to be, not on supervision."""
    proc, log = run(scenario, "--rate", rate, tmp_path=tmp_path, wait=False)
    state = wait_state(tmp_path / "run.services")
    clock = SimClock(state["endpoint"])
    try:
        clock.wait_until(at_s)
        os.killpg(state["pids"][service], signal.SIGKILL)
        out, err = proc.communicate(timeout=180)
    finally:
        clock.close()
    s = summary(out)
    assert proc.returncode == 0 and s["reached"] and s["collisions"] == 0, why(s, err, log)
    assert s["restarts"] == {service: 1}
    clock.summary = s
    return clock, log


def test_controller_killed_the_base_brakes_the_controller_returns_and_the_goal_is_reached(tmp_path):
    # u-trap, static: a restarted controller needs about a second of scans to re-track moving
    # obstacles, and at real time the outcome then depends on where a mover happens to be.
    clock, log = kill_mid_run(tmp_path, "controller", 4.0, "2", scenario="u-trap")
    assert clock.watchdog_seen, "the base's watchdog never engaged while the controller was gone"
    # The recorded speed falls while no commands come.
    odom = [codec.decode("nav_msgs/msg/Odometry", d) for t, _, d in read_log(log) if t == "/odom"]
    v = [(to_sec(m.header.stamp), m.twist.twist.linear.x) for m in odom]
    after = [vv for tt, vv in v if tt > 4.0]
    assert min(after) < max(vv for tt, vv in v if 3.5 < tt <= 4.0) - 0.1


def test_planner_killed_the_controller_keeps_the_plan_and_the_planner_replans(tmp_path):
    # real time: the run must outlast the restart (at rate 2 under load the goal came first)
    clock, log = kill_mid_run(tmp_path, "planner", 2.0, "1")
    plans = [t for t, _, _ in read_log(log) if t == "/plan"]
    assert len(plans) >= 2, "the restarted planner did not republish"


def test_recorder_killed_the_log_is_recoverable(tmp_path):
    clock, log = kill_mid_run(tmp_path, "recorder", 5.0, "2")  # not lockstep: seconds of data on disk
    r = subprocess.run(wolfnav_cmd("report", str(log), "--json"), cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "recover" in r.stderr.lower()
    rep = json.loads(r.stdout.strip().splitlines()[-1])
    assert rep["path_length_m"] > 0 and rep["recovered"]


def test_lockstep_holds_time_while_the_recorder_restarts_so_the_log_ends_at_the_goal(tmp_path):
    # Before the hold, a lockstep run finished before the restarted recorder subscribed: its part
    # held one latched goal_pose and no odom, and the recording said nothing of how the run ended.
    from wolfnav.bench import chaos_logs
    clock, log = kill_mid_run(tmp_path, "recorder", 3.0, "0")
    parts = chaos_logs.recording_parts(log)
    assert len(parts) == 2, parts
    odom = [codec.decode("nav_msgs/msg/Odometry", d) for t, _, d in read_log(parts[1]) if t == "/odom"]
    stamps = [to_sec(o.header.stamp) for o in odom]
    sim_log = (tmp_path / "run.services" / "sim.log").read_text()
    held = re.search(r"time goes on at t = ([0-9.]+) s", sim_log)
    assert held, sim_log[-2000:]
    # The hold begins when the sim sees the recorder's token go, which under load is a few tenths of
    # lockstep seconds after the kill (once at 3.80 s for a kill seen at 3.0 s): from there on no
    # time may be lost, so the second part starts at the held time (its next odom, 0.02 s on).
    assert stamps and stamps[0] <= float(held.group(1)) + 0.05, \
        f"the second part starts at t = {stamps[:1]} s, not where time was held ({held.group(1)} s)"
    assert goal_miss_m(odom, "paper-s1") <= load_scenario("paper-s1").robot.goal_tolerance_m
    assert stamps[-1] >= clock.summary["time_s"] - 0.1, (stamps[-1], clock.summary)


FOREIGN_TF = ("map", "odom")  # what a bridged robot's localisation puts on /tf (ours is odom -> base_link)
FOREIGN_KEY = "battery_state"  # a key of a type the table does not know


def vandalize(node, stop: threading.Event) -> None:
    """Every 20 ms: garbage on every table key, and what a bridged robot adds to the bus: a
    well-formed /tf of its own and a key we have no type for."""
    pubs = {k: node.raw_publisher(k) for k in topics.TOPICS}
    foreign_key = node.raw_publisher(FOREIGN_KEY)
    tf = codec.encode("tf2_msgs/msg/TFMessage", tf_message([transform_stamped(0.0, *FOREIGN_TF, 0.5, -0.25, 0.1)]))
    junk = [b"", b"\x00\x01\x00\x00\xff\xff\xff\x7f", os.urandom(64), os.urandom(1500)]
    i = 0
    while not stop.is_set():
        for p in pubs.values():
            p.put(junk[i % len(junk)])
        pubs["tf"].put(tf)
        foreign_key.put(junk[i % len(junk)])
        i += 1
        stop.wait(0.02)


def test_garbage_on_every_key_during_a_run(tmp_path):
    """No service dies of it, and (issue 15) the recording has no schemaless channel: ros2 bag and
    rosbags read it whole, the foreign /tf with its schema, the garbage counted in the sidecar."""
    from wolfnav.bus import BusOptions, Node
    proc, log = run("paper-s2", "--rate", "0", tmp_path=tmp_path, wait=False)
    state = wait_state(tmp_path / "run.services")
    node = Node("vandal", BusOptions(connect=[state["endpoint"]]), strict=False)
    stop = threading.Event()
    t = threading.Thread(target=vandalize, args=(node, stop))
    t.start()
    try:
        out, err = proc.communicate(timeout=240)
    finally:
        stop.set()
        t.join()
        node.close()
    s = summary(out)
    assert proc.returncode == 0 and s["reached"] and s["collisions"] == 0, err[-2000:]
    assert s["restarts"] == {}, "a service died from garbage"
    assert_every_channel_typed(log)
    assert_rosbags_reads_the_foreign_tf(log)
    assert_garbage_set_aside_and_counted(log)


def assert_every_channel_typed(log: Path) -> None:
    """No channel without a schema: rosbag2's MCAP reader refuses the whole file over one."""
    with open(log, "rb") as f:
        s = make_reader(f).get_summary()
    assert s.channels and [c.topic for c in s.channels.values() if c.schema_id == 0] == []
    names = {c.topic: s.schemas[c.schema_id].name for c in s.channels.values()}
    assert names["/tf"] == "tf2_msgs/msg/TFMessage" and "/" + FOREIGN_KEY not in names


def assert_rosbags_reads_the_foreign_tf(log: Path) -> None:
    """rosbags opens the bag folder and the bare file alike; /tf holds the sim's and the robot's frames."""
    from rosbags.rosbag2 import Reader

    with Reader(log) as bare:
        listed = {c.topic: (c.msgtype, c.msgcount) for c in bare.connections}
    with Reader(log.with_suffix("")) as bag:
        assert {c.topic: (c.msgtype, c.msgcount) for c in bag.connections} == listed
        tf = [c for c in bag.connections if c.topic == "/tf"]
        frames = {(t.header.frame_id, t.child_frame_id) for c, _, raw in bag.messages(connections=tf)
                  for t in codec.TYPESTORE.deserialize_cdr(raw, c.msgtype).transforms}
    assert {FOREIGN_TF, ("odom", "base_link")} <= frames


def assert_garbage_set_aside_and_counted(log: Path) -> None:
    """Every key's garbage, and the untyped key whole, in the sidecar; counted per key in the file's
    counts and in metadata.yaml, as the recorder counts them."""
    from ruamel.yaml import YAML

    from wolfnav.recorder.writer import COUNTS_NAME, sidecar_path

    aside = [json.loads(line) for line in sidecar_path(log).read_text().splitlines()]
    with open(log, "rb") as f:
        counts = {m.name: m.metadata for m in make_reader(f).iter_metadata()}[COUNTS_NAME]
    per_key = Counter(a["key"] for a in aside)
    assert set(per_key) == {*topics.TOPICS, FOREIGN_KEY}
    assert {k: str(n) for k, n in per_key.items()} == {k[len("undecoded/"):]: v for k, v in counts.items()
                                                       if k.startswith("undecoded/")}
    assert counts[f"received/{FOREIGN_KEY}"] == counts[f"undecoded/{FOREIGN_KEY}"]
    assert {a["reason"] for a in aside if a["key"] == FOREIGN_KEY} == {"no known ROS type for this key"}
    assert all(a["reason"].startswith("not a valid ") for a in aside if a["key"] != FOREIGN_KEY)
    assert counts["received"] == counts["written"] and counts["undecoded"] == str(len(aside))
    info = YAML(typ="safe").load((log.with_suffix("") / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["custom_data"]["wolfnav.undecoded"] == str(len(aside))
    assert (log.with_suffix("") / info["custom_data"]["wolfnav.undecoded_file"]).is_file()


def test_a_sim_status_saying_goal_reached_with_the_robot_away_is_no_success(tmp_path):
    """Issue 18 item 4: one sim/status with goal_reached = true from a bus client made `wolfnav run`
    exit 0 after 0.33 m, and `wolfnav report` agreed. Success needs the ground-truth pose there."""
    from wolfnav.bus import BusOptions, Node
    proc, log = run("paper-s2", "--rate", "1", "--timeout", "4", tmp_path=tmp_path, wait=False)
    try:
        state = wait_state(tmp_path / "run.services")
        liar = Node("liar", BusOptions(connect=[state["endpoint"]]), strict=False)
        try:
            liar.subscribe("sim/status")
            pub = liar.publisher("sim/status")
            lies = 0
            deadline = time.monotonic() + 120
            while lies < 3 and time.monotonic() < deadline and proc.poll() is None:  # copies of real ones
                ev = liar.next_event(0.5)
                if ev is None or not ev.msg.running or ev.msg.goal_reached or to_sec(ev.msg.header.stamp) < 0.5 * (lies + 1):
                    continue
                ev.msg.goal_reached, ev.msg.distance_to_goal_m = True, 0.0
                pub.put(ev.msg)
                lies += 1
            assert lies >= 1, "the run never got going"
        finally:
            liar.close()
        out, err = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    s = summary(out)
    assert proc.returncode == 1 and not s["reached"] and "timeout" in s["reason"], (s, err[-2000:])
    assert s["rejected_goal_claims"] >= lies and "from the goal" in s["notes"][0]
    r = subprocess.run(wolfnav_cmd("report", str(log), "--json"), cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout.strip().splitlines()[-1])
    assert rep["reached"] is False and rep["t_reached_s"] is None


def test_malformed_scenario_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n[world]\nbounds = [0, 0, 10, 10]\n[robot]\nradius = -0.2\nstart = [1, 1]\ngoal = [9, 9]\n')
    r = subprocess.run(wolfnav_cmd("run", str(bad)), cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "robot.radius" in lines[0] and str(bad) in lines[0]
    assert "Traceback" not in r.stderr


def test_walled_in_goal_exits_1_with_the_planners_reason(tmp_path):
    walled = tmp_path / "walled.toml"
    boxes = "".join(f'[[obstacle]]\ntype = "box"\ncenter = [{x}, {y}]\nsize = [{w}, {h}]\n'
                    for x, y, w, h in ((8, 9.2, 2.8, 0.4), (8, 6.8, 2.8, 0.4), (6.8, 8, 0.4, 2.8), (9.2, 8, 0.4, 2.8)))
    walled.write_text('name = "walled"\n[world]\nbounds = [0, 0, 10, 10]\n[robot]\nradius = 0.2\nstart = [1, 1]\n'
                      'goal = [8, 8]\n' + boxes)
    code, out, err, log = run(str(walled), "--rate", "0", tmp_path=tmp_path)
    s = summary(out)
    assert code == 1 and not s["reached"]
    assert "unreachable" in s["reason"]


def test_viz_headless_writes_a_valid_rerun_recording(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    log = tmp_path / "viz.mcap"
    r = subprocess.run(wolfnav_cmd("run", "paper-dyn-1", "--rate", "0", "--viz", "--json", "--quiet", "--record", str(log)),
                       cwd=REPO, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    rrd = log.with_suffix(".rrd")
    assert rrd.exists() and rrd.stat().st_size > 0
    # the summary names the file, in the JSON and in the human lines
    assert summary(r.stdout)["viz"] == str(rrd) and f"viz: {rrd}" in r.stderr
    v = subprocess.run([sys.executable, "-m", "rerun", "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=120)
    assert v.returncode == 0, v.stderr
