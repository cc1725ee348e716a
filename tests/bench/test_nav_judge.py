"""The nav bench's contact judgment against hand-made runs whose outcome is known by construction.

Each run is the real sim core (pymunk contacts, the base's dynamics) fed straight commands, its
messages written by the recorder's writer: a robot driving into a disc, one passing a disc with 1 cm
between their edges, and a box running into a robot that stands still. No processes, no planner.
"""
from __future__ import annotations

import math
import tomllib

import pytest

from wolfnav import topics
from wolfnav.bench.judge import describe, judge, scores
from wolfnav.logs.reader import read_log
from wolfnav.recorder.writer import LogWriter
from wolfnav.schemas import codec
from wolfnav.schemas import messages as m
from wolfnav.sim2d.handler import SimHandler
from wolfnav.world.scenario import parse_scenario
from wolfnav.sim2d.world import Sim

WORLD = """
[world]
bounds = [-1.0, -3.0, 8.0, 3.0]
[robot]
radius = 0.2
start = [0.0, {y}, 0.0]
goal = [7.0, {y}]
"""
DISC = """
[[obstacle]]
type = "circle"
center = [3.0, 0.0]
radius = 0.5
"""
MOVING_BOX = """
[[obstacle]]
type = "box"
center = [3.0, 0.0]
size = [0.4, 0.4]
velocity = [-0.5, 0.0]
"""


def handmade_run(path, text: str, v_mps: float, duration_s: float):
    """Drive at v_mps straight ahead for duration_s of sim time and record everything the sim says."""
    scenario = parse_scenario(tomllib.loads(text), source="handmade")
    writer = LogWriter(str(path), "", {"robot_radius_m": "0.2", "goal_tolerance_m": "0.25"})
    sim = SimHandler(Sim(scenario, 0))
    seq = [0]

    def write(key, msg, t_s):
        seq[0] += 1
        writer.write(key, codec.encode(topics.type_of(key), msg), int(round(t_s * 1e9)) * 1000 + seq[0])

    batch = sim.start()
    while sim.sim.t < duration_s:
        for key, msg in batch:
            write(key, msg, sim.sim.t)
        sim.on_message("cmd_vel", m.twist_stamped(sim.sim.t, v_mps, 0.0))
        batch = sim.step()
    writer.finish()
    return scenario, read_log(str(path))


def test_known_contact_is_found_with_time_obstacle_speed_and_fault(tmp_path):
    scenario, log = handmade_run(tmp_path / "hit.mcap", WORLD.format(y=0.0) + DISC, 0.5, 8.0)
    v = judge(log, scenario, shortest_m=7.5, timeout_s=8.0)
    assert v["outcome"] == "contact" and not v["success"]
    assert v["contact_with"] == 0
    # the sim's contact time is where the recorded ground-truth pose first touches the disc
    touch = min(m.to_sec(o.header.stamp) for _, o in log.decoded("odom")
                if math.hypot(m.odom_state(o)[0] - 3.0, m.odom_state(o)[1]) <= 0.5 + 0.2 + 1e-9)
    assert v["contact_t_s"] == pytest.approx(touch, abs=0.021)  # odom every 20 ms, contacts every 10 ms
    assert v["contact_speed_mps"] == pytest.approx(0.5, abs=0.02)
    assert v["at_fault"] is True and v["toward_mps"] == pytest.approx(0.5, abs=0.02)
    assert v["spl"] == 0.0 and v["barn_score"] == 0.0
    assert "contact with obstacle 0" in describe(v) and "at fault" in describe(v)


def test_near_miss_of_one_centimetre_is_not_a_contact(tmp_path):
    # robot centre 0.5 + 0.2 + 0.01 m off the disc's centre line: 1 cm between the edges at the pass
    scenario, log = handmade_run(tmp_path / "miss.mcap", WORLD.format(y=0.71) + DISC, 0.5, 8.0)
    v = judge(log, scenario, shortest_m=7.0, timeout_s=8.0)
    assert not v["contact"] and v["outcome"] == "timeout"
    assert v["min_clearance_m"] == pytest.approx(0.01, abs=1e-3)
    assert "contact_with" not in v


def test_mover_hitting_a_standing_robot_is_not_its_fault(tmp_path):
    scenario, log = handmade_run(tmp_path / "struck.mcap", WORLD.format(y=0.0) + MOVING_BOX, 0.0, 8.0)
    v = judge(log, scenario, shortest_m=7.0, timeout_s=8.0)
    assert v["outcome"] == "contact" and v["contact_with"] == 0
    assert v["at_fault"] is False and v["contact_speed_mps"] == pytest.approx(0.0, abs=1e-6)
    assert v["obstacle_speed_mps"] == pytest.approx(0.5, abs=0.01)
    # front edge of the box at 2.8 m reaches the robot's edge at 0.2 m after 2.6 m at 0.5 m/s
    assert v["contact_t_s"] == pytest.approx(5.2, abs=0.05)


def test_spl_and_barn_score_follow_their_definitions():
    s = scores(True, 12.0, 20.0, 10.0)
    assert s["path_ratio"] == pytest.approx(1.2) and s["spl"] == pytest.approx(10 / 12)
    t_opt = 10.0 / 2.0
    assert s["barn_score"] == pytest.approx(t_opt / 20.0)
    assert scores(True, 10.0, 1.0, 10.0)["barn_score"] == pytest.approx(t_opt / (2 * t_opt))  # clipped below
    assert scores(True, 10.0, 100.0, 10.0)["barn_score"] == pytest.approx(t_opt / (8 * t_opt))  # and above
    assert scores(False, 10.0, 20.0, 10.0)["spl"] == 0.0
    assert scores(True, 10.0, 20.0, math.inf)["spl"] is None
