"""Process tests of graph files: `run --graph` with the shipped default file drives exactly as
`run` (the same odometry in lockstep, with plain Twist commands too; its recording carries TF),
and the two-robot graph brings both robots to their goals on one router (the same odometry and
cmd_vel payloads for the robot that drives paper-s1)."""
import json

import pytest

from wolfnav.launcher.graph import shipped_graphs
from wolfnav.logs.reader import read_log
from wolfnav.schemas import codec
from wolfnav.schemas.messages import to_sec
from tests.launcher.test_run_e2e import run

pytestmark = pytest.mark.process

TYPES = {"odom": "nav_msgs/msg/Odometry", "cmd_vel": "geometry_msgs/msg/TwistStamped"}


def motion(log) -> dict[str, list[bytes]]:
    """Odometry and cmd_vel payloads of a lockstep recording, from the first tick of motion on,
    repeats dropped (a waiting lockstep sim republishes its state); cmd_vel only before the last
    odometry stamp, since the command answering the final state races the launcher's stop."""
    out = {key: _stamped_motion(log, key) for key in TYPES}
    t_end = out["odom"][-1][0]
    out["cmd_vel"] = [(t, d) for t, d in out["cmd_vel"] if t < t_end]
    return {k: [d for _, d in v] for k, v in out.items()}


def motion_of(log, key: str) -> list[bytes]:
    """One key's payloads as `motion` takes them (all of them, for odom)."""
    return [d for _, d in _stamped_motion(log, key)]


def _stamped_motion(log, key: str) -> list[tuple[float, bytes]]:
    seq = [m.data for m in read_log(log, keys=[key]).messages]
    stamps = [to_sec(codec.decode(TYPES[key], d).header.stamp) for d in seq]
    return [(t, d) for i, (t, d) in enumerate(zip(stamps, seq)) if t > 0 and (i == 0 or d != seq[i - 1])]


@pytest.fixture(scope="module")
def plain_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("plain")
    code, out, err, log = run("paper-s1", "--rate", "0", tmp_path=tmp, name="plain")
    assert code == 0, err[-2000:]
    return out, err, log


def test_the_default_graph_file_with_twist_commands_drives_byte_identically_to_run(plain_run, tmp_path):
    """`run --graph default.toml --cmd-vel-type twist` drives exactly as `run`: the graph file gives
    the same services the same arguments, and with plain Twists (no stamp: the sim takes each as
    its open tick's answer) the odometry is the same to the byte. Its recording carries the Twists
    as such, the sim's /tf (odom -> base_link, the odom pose) and latched /tf_static (base_link ->
    laser), read with rosbags' Reader and mcap-ros2-support's decoder. (report and view on a Twist
    bag: tests/logs/test_rosbag2.py.)"""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.interfaces import QosDurability
    from rosbags.rosbag2 import Reader

    out_a, err_a, log_a = plain_run
    code, out_b, err_b, log = run("paper-s1", "--rate", "0", "--graph", str(shipped_graphs()["default"]),
                                  "--cmd-vel-type", "twist", tmp_path=tmp_path, name="graph")
    assert code == 0, err_b[-2000:]
    a = motion(log_a)
    assert len(a["odom"]) > 100 and len(a["cmd_vel"]) > 20
    assert motion_of(log, "odom") == a["odom"]
    status = codec.decode("wolfnav_msgs/msg/SimStatus", read_log(log, keys=["sim/status"]).messages[-1].data)
    assert status.lockstep_misses == 0 and status.ignored_commands == 0  # every tick answered by a Twist
    # --json: the JSON object alone on stdout, the human summary on stderr
    for out, err in ((out_a, err_a), (out_b, err_b)):
        assert len(out.strip().splitlines()) == 1 and json.loads(out)["reached"]
        assert "reached the goal" in err

    with Reader(log.with_suffix("")) as bag:  # the bag folder beside the MCAP
        conns = {c.topic: c for c in bag.connections}
        assert conns["/cmd_vel"].msgtype == "geometry_msgs/msg/Twist"
        assert conns["/tf"].msgtype == conns["/tf_static"].msgtype == "tf2_msgs/msg/TFMessage"
        assert conns["/tf_static"].ext.offered_qos_profiles[0].durability == QosDurability.TRANSIENT_LOCAL
        frames = {}
        for c, _, raw in bag.messages(connections=[conns["/tf"], conns["/tf_static"]]):
            for tf in codec.TYPESTORE.deserialize_cdr(raw, c.msgtype).transforms:
                frames.setdefault(c.topic, set()).add((tf.header.frame_id, tf.child_frame_id))
    assert frames == {"/tf": {("odom", "base_link")}, "/tf_static": {("base_link", "laser")}}

    with open(log, "rb") as f:  # an independent decoder of the same file: tf(t) is odom(t)'s pose
        at = {}
        for _, ch, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=["/tf", "/odom"]):
            head, p = ((msg.header, msg.pose.pose.position) if ch.topic == "/odom" else
                       (msg.transforms[0].header, msg.transforms[0].transform.translation))
            at.setdefault((head.stamp.sec, head.stamp.nanosec), {})[ch.topic] = (p.x, p.y)
    assert len(at) > 100 and all(v["/tf"] == v["/odom"] for v in at.values())


def test_two_namespaced_robots_on_one_router_reach_their_goals(plain_run, tmp_path):
    code, out, err, log = run("paper-s2", "--rate", "0", "--graph", "two-robots", tmp_path=tmp_path, name="two")
    s = json.loads(out)
    assert code == 0 and s["reached"], (s, err[-3000:])
    assert set(s["robots"]) == {"robot1", "robot2"}
    for ns, r in s["robots"].items():
        assert r["reached"] and r["collisions"] == 0, (ns, r)
        assert r["log"] == str(tmp_path / f"two.{ns}.mcap")
    # robot2 drives paper-s1 in its own namespace and world: the same motion as the plain run of it
    assert motion(s["robots"]["robot2"]["log"]) == motion(plain_run[2])
    odom1 = read_log(s["robots"]["robot1"]["log"], keys=["odom"]).messages
    assert len(odom1) > 100
