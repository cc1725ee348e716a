"""Lockstep runs that replan are still deterministic: the controller holds cmd_vel(t) until the
planner has answered the replan request stamped t, so a new plan always takes effect at the same
sim time, however long the planner took on the wall clock.

The world forces replans: a gate (a moving box, so not on the planner's map) closes a corridor
and slides open slowly, the robot waits behind it, makes no progress for 5 s and asks.
"""
import json
import subprocess
from pathlib import Path

import pytest
from mcap.reader import make_reader

from wolfnav.schemas import codec
from wolfnav.schemas.messages import to_sec
from tests.procs import REPO, communicate_all, wolfnav_cmd

pytestmark = pytest.mark.process

GATE = """\
name = "gate"
description = "a 2 m corridor closed by a gate that slides open slowly: the robot gets stuck and asks for a replan"

[world]
bounds = [-1.0, -1.0, 7.0, 1.0]

[robot]
radius = 0.2
start = [0.0, 0.0]
goal = [6.0, 0.0]
goal_tolerance = 0.25

[[obstacle]]
type = "box"
center = [2.5, 0.0]
size = [0.4, 2.0]
angle = 0.0
velocity = [0.0, 0.06]   # a gap opens below it, wide enough for the robot after ~10 s
"""


def run_lockstep(scenario: str, seed: int, *logs: Path) -> list[dict]:
    """One lockstep run per log, all at once (their outcome may not depend on a neighbour's load);
    their summaries."""
    procs = [subprocess.Popen(wolfnav_cmd("run", scenario, "--rate", "0", "--seed", str(seed), "--timeout", "40",
                                          "--json", "--quiet", "--record", str(log),
                                          "--service-logs", str(log.with_suffix(".services"))),
                              cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              start_new_session=True) for log in logs]
    out = []
    for code, stdout, stderr in communicate_all(procs):
        assert code in (0, 1), stderr[-2000:]  # 1: ran but missed the goal; still comparable
        out.append(json.loads(stdout.strip().splitlines()[-1]))
    return out


def messages(log: Path, topic: str) -> list[bytes]:
    with open(log, "rb") as f:
        return [msg.data for _, ch, msg in make_reader(f).iter_messages(log_time_order=False) if ch.topic == topic]


def moving_odoms(log: Path) -> list[tuple[float, bytes]]:
    """(stamp, payload) of /odom from the first with a stamp > 0 (lockstep republishes t = 0 until
    the first plan)."""
    seq = messages(log, "/odom")
    stamps = [to_sec(codec.decode("nav_msgs/msg/Odometry", d).header.stamp) for d in seq]
    first = next(i for i, t in enumerate(stamps) if t > 0)
    return list(zip(stamps[first:], seq[first:]))


def test_two_lockstep_runs_with_replans_give_identical_odometry(tmp_path):
    scenario = tmp_path / "gate.toml"
    scenario.write_text(GATE)
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    sa, sb = run_lockstep(str(scenario), 5, a, b)
    # reaching the goal is not the point here (the controller's stuck handling decides that)
    assert (sa["reached"], sa["collisions"], sa["time_s"]) == (sb["reached"], sb["collisions"], sb["time_s"]), (sa, sb)

    plans = messages(a, "/plan")
    assert len(plans) >= 2, "no replan happened: the test does not cover the handshake"
    answers = [codec.decode("wolfnav_msgs/msg/PlannerStatus", d) for d in messages(a, "/planner/status")]
    requests = [to_sec(s.header.stamp) for s in
                (codec.decode("wolfnav_msgs/msg/ControllerStatus", d) for d in messages(a, "/controller/status"))
                if s.replan_requested]
    # every request got its answer, stamped with it (ok, declined, or a failure reason)
    assert requests and set(requests) <= {to_sec(s.header.stamp) for s in answers}
    assert any(s.status == "ok" and to_sec(s.header.stamp) in requests for s in answers)
    # no tick of the sim gave up waiting: each held cmd_vel came in time
    last = codec.decode("wolfnav_msgs/msg/SimStatus", messages(a, "/sim/status")[-1])
    assert last.lockstep_misses == 0

    oa, ob = moving_odoms(a), moving_odoms(b)
    # The end of a recording is wall-clock dependent (the sim runs on after the goal until the
    # launcher stops it, and the recorder may stop a few ticks before the sim): compare up to the
    # last stamp both files hold, which must be within a second of the goal.
    end = min(oa[-1][0], ob[-1][0])
    assert end >= sa["time_s"] - 1.0, (end, sa["time_s"])
    oa, ob = [d for t, d in oa if t <= end], [d for t, d in ob if t <= end]
    assert len(oa) > 100 and oa == ob
    assert messages(a, "/plan") == messages(b, "/plan")
