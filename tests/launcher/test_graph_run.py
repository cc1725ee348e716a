"""Process tests of graph files: `run --graph` with the shipped default file drives exactly as
`run` (the same odometry and cmd_vel payloads in lockstep), and the two-robot graph brings both
robots to their goals on one router."""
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
    out = {}
    for key, typ in TYPES.items():
        seq = [m.data for m in read_log(log, keys=[key]).messages]
        stamps = [to_sec(codec.decode(typ, d).header.stamp) for d in seq]
        out[key] = [(t, d) for i, (t, d) in enumerate(zip(stamps, seq)) if t > 0 and (i == 0 or d != seq[i - 1])]
    t_end = out["odom"][-1][0]
    out["cmd_vel"] = [(t, d) for t, d in out["cmd_vel"] if t < t_end]
    return {k: [d for _, d in v] for k, v in out.items()}


@pytest.fixture(scope="module")
def plain_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("plain")
    code, out, err, log = run("paper-s1", "--rate", "0", tmp_path=tmp, name="plain")
    assert code == 0, err[-2000:]
    return out, err, log


def test_run_with_the_default_graph_file_is_byte_identical_to_run(plain_run, tmp_path):
    out_a, err_a, log_a = plain_run
    code, out_b, err_b, log_b = run("paper-s1", "--rate", "0", "--graph", str(shipped_graphs()["default"]),
                                    tmp_path=tmp_path, name="graph")
    assert code == 0, err_b[-2000:]
    a, b = motion(log_a), motion(log_b)
    assert len(a["odom"]) > 100 and len(a["cmd_vel"]) > 20
    assert a == b
    # --json: the JSON object alone on stdout, the human summary on stderr
    for out, err in ((out_a, err_a), (out_b, err_b)):
        assert len(out.strip().splitlines()) == 1 and json.loads(out)["reached"]
        assert "reached the goal" in err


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
