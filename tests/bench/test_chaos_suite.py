"""`wolfnav bench chaos`: its own bookkeeping. The detector of deaths from input on hand-made
logs, the ground truth that ignores the bench's own publications, and in reduced form two short
lockstep runs with one garbage flood and one SIGKILL each."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from wolfnav.bench import chaos, chaos_logs, chaos_payloads

SURVIVED = """\
12:00:01 planner INFO planning on a 120x120 map
12:00:02 planner WARNING planner: callback for 'map' raised:
Traceback (most recent call last):
  File "/x/bus/node.py", line 170, in on_sample
    deliver(Event(key, msg, now))
KeyError: 'survived'
12:00:03 planner INFO still here
"""
FATAL = """\
Traceback (most recent call last):
  File "/x/planner/handler.py", line 40, in on_map
    grid = grid_arrays(msg)
ValueError: map data has 100 cells, info says 3188x2561

During handling of the above exception, another exception occurred:

Traceback (most recent call last):
  File "/x/bus/service.py", line 60, in run_service
    code = int(loop(node) or 0)
           ^^^^^^^^^^^^^^^^^^^
  File "/x/planner/node.py", line 80, in loop
    raise RuntimeError("planner loop failed")
RuntimeError: planner loop failed
"""


def test_tracebacks_are_read_to_their_exception_line():
    assert chaos_logs.tracebacks(SURVIVED) == ["KeyError: 'survived'"]
    assert chaos_logs.tracebacks(SURVIVED + FATAL) == [
        "KeyError: 'survived'", "ValueError: map data has 100 cells, info says 3188x2561",
        "RuntimeError: planner loop failed"]
    assert chaos_logs.last_traceback(SURVIVED + FATAL) == "RuntimeError: planner loop failed"
    assert chaos_logs.last_traceback("12:00 planner INFO fine\nThread 0x7f (most recent call first):\n  File x") is None


def test_launcher_exit_lines_give_service_and_status():
    text = ("13:19:51 launcher WARNING planner exited with status 1; restarting in 0.5 s (try 1/3)\n"
            "13:19:51 launcher WARNING controller exited with status -9; restarting in 0.5 s (try 1/3)\n"
            "sim exited with status 1 (not restartable); its output ends:")
    assert chaos_logs.launcher_exits(text) == [("planner", 1), ("controller", -9), ("sim", 1)]
    restarted = "13:19:52 launcher INFO restarted planner (try 1/3)\n13:19:55 launcher INFO restarted planner (try 2/3)"
    assert chaos_logs.launcher_restarts(restarted) == {"planner": 2}


def test_recording_parts_follow_the_launcher_s_naming(tmp_path):
    record = tmp_path / "run-0.mcap"
    assert chaos_logs.part_path(record, 0) == record
    assert chaos_logs.part_path(record, 1) == tmp_path / "run-0.part2.mcap"
    for name in ("run-0.mcap", "run-0.part10.mcap", "run-0.part2.mcap", "run-1.part2.mcap"):
        (tmp_path / name).write_bytes(b"")
    assert [p.name for p in chaos_logs.recording_parts(record)] == ["run-0.mcap", "run-0.part2.mcap", "run-0.part10.mcap"]


def _inc(text: str, killed=False, ended=10.0) -> chaos.Incarnation:
    return chaos.Incarnation("planner", 42, 0, 0.0, ended_mono=ended, log_text=text, killed=killed, sim_t_end=4.0)


def _fault(kind: str, mono: float | None, target="map") -> chaos.Fault:
    return chaos.Fault(kind, 1.0, target, injected_sim_s=1.0 if mono is not None else None, injected_mono=mono,
                       detail="60 on map")


def test_a_death_is_from_input_only_with_a_traceback_after_an_input_fault():
    flood = _fault("flood", 5.0)
    d = chaos.classify_death(_inc(SURVIVED + FATAL), [flood], 1)
    assert d["cause"] == "input" and d["traceback"] == "RuntimeError: planner loop failed"
    assert d["after_fault"].startswith("flood:map@1") and d["status"] == 1
    # the same traceback with no input fault before the death is a crash
    assert chaos.classify_death(_inc(FATAL), [_fault("flood", 11.0)], 1)["cause"] == "crash"
    assert chaos.classify_death(_inc(FATAL), [_fault("flood", None)], 1)["cause"] == "crash"
    assert chaos.classify_death(_inc(FATAL), [_fault("kill", 5.0, "planner")], 1)["cause"] == "crash"
    # our SIGKILL is a kill even if an earlier, survived traceback sits in its log
    assert chaos.classify_death(_inc(SURVIVED, killed=True), [flood], -9)["cause"] == "kill"
    assert chaos.classify_death(_inc("12:00 planner INFO bye\n"), [flood], 0)["cause"] == "exit"


def _report(**kw) -> dict:
    base = {"run": 3, "deaths": [], "kills": [], "reached": False, "wrong_success": False,
            "ground_truth": {"known": True, "distance_m": 0.1, "within": True}}
    return {**base, **kw}


def test_findings_name_the_service_the_fault_and_the_traceback():
    death = chaos.classify_death(_inc(FATAL), [_fault("flood", 5.0)], 1)
    (line,) = chaos.findings(_report(deaths=[death]))
    assert line.startswith("run 3: planner DIED FROM INPUT after flood:map@1") and line.endswith("planner loop failed")
    (line,) = chaos.findings(_report(kills=[{"service": "recorder", "sim_s": 2.0, "recovered": False}]))
    assert "recorder" in line and "never came back" in line
    wrong = _report(reached=True, wrong_success=True, ground_truth={"known": True, "distance_m": 13.67, "within": False})
    (line,) = chaos.findings(wrong)
    assert "WRONG SUCCESS" in line and "13.67 m" in line
    assert chaos.findings(_report(reached=True)) == []
    # a kill the run ended before a restart was due is neither recovered nor a finding
    assert chaos.findings(_report(kills=[{"service": "planner", "sim_s": 9.9, "recovered": None}])) == []


def test_a_kill_just_before_the_run_ends_is_not_counted_unrecovered(tmp_path):
    ctx = chaos.RunContext(0, 0.0, 0, "paper-s1", tmp_path, [])
    tap = {"alive_up": {}, "cmd_vel_mono": []}
    kill = {"service": "planner", "sim_s": 9.0, "mono": 100.0, "pid": 1}
    assert chaos._kill_report(ctx, kill, {}, tap, run_end_mono=100.0 + chaos.RECOVERY_DUE_S - 0.5)["recovered"] is None
    assert chaos._kill_report(ctx, kill, {}, tap, run_end_mono=100.0 + chaos.RECOVERY_DUE_S + 0.5)["recovered"] is False
    tap["alive_up"]["planner"] = [101.2]
    assert chaos._kill_report(ctx, kill, {}, tap, run_end_mono=101.5)["recovered"] is True


def test_ground_truth_leaves_the_bench_s_own_odom_out():
    from wolfnav.logs.reader import Log, Message
    from wolfnav.schemas import messages as m

    def odom(t, x, y):
        return Message("odom", "nav_msgs/msg/Odometry", chaos_payloads.encode("odom", m.odometry(t, x, y, 0, 0, 0)),
                       int(t * 1e9), int(t * 1e9))

    real, spoof = odom(5.0, 3.0, 4.0), odom(9.0, 10.0, 10.0)
    log = Log("x.mcap", [real, spoof])
    assert chaos_logs.final_pose([log], exclude=set()) == (10.0, 10.0, 9.0)
    assert chaos_logs.final_pose([log], exclude={spoof.data}) == (3.0, 4.0, 5.0)
    assert chaos_logs.final_pose([None], exclude=set()) is None


def test_a_recording_that_misses_the_end_is_flagged_and_the_pose_heard_live_is_the_truth(tmp_path, monkeypatch):
    # chaos runs 16-48 of the first study: a stopped or killed recorder missed the end of a lockstep
    # run; judged from the recording alone, a run that reached the goal looked like a wrong success
    from wolfnav.logs.reader import Log, Message
    from wolfnav.schemas import messages as m

    ctx = chaos.RunContext(0, 0.0, 0, "paper-s1", tmp_path, [])
    data = chaos_payloads.encode("odom", m.odometry(4.0, 3.0, 4.0, 0, 0, 0))
    log = Log(str(ctx.record), [Message("odom", "nav_msgs/msg/Odometry", data, 4_000_000_000, 4_000_000_000)])
    monkeypatch.setattr(chaos_logs, "read_part", lambda p: log if p == ctx.record else None)
    ctx.record.write_bytes(b"")
    goal = (13.0, 13.0)
    gt = chaos._ground_truth(ctx, set(), goal, 0.25, heard=(12.9, 13.0, 14.2))
    assert gt["within"] and gt["sim_s"] == 14.2 and gt["log_ends_s"] == 4.0
    assert "log ends 4 s" in chaos.table_row(_row(gt))["ground_truth"]
    gt = chaos._ground_truth(ctx, set(), goal, 0.25, heard=(3.0, 4.0, 4.0))  # the log saw the end
    assert not gt["within"] and "log_ends_s" not in gt
    gt = chaos._ground_truth(ctx, set(), goal, 0.25, heard=None)
    assert gt["distance_m"] > 10 and "log_ends_s" not in gt


def _row(gt):
    return {"run": 0, "rate": 0.0, "reached": True, "reason": "", "ground_truth": gt, "faults": [], "restarts": {},
            "deaths": [], "kills": [], "stops": [], "wall_s": 1.0}


def test_plans_are_seeded_and_parsed():
    kinds = list(chaos.KINDS)
    a = chaos.draw_plan(np.random.default_rng(7), kinds, 4, 10.0)
    b = chaos.draw_plan(np.random.default_rng(7), kinds, 4, 10.0)
    assert [f.public() for f in a] == [f.public() for f in b]
    assert all(0.5 <= f.at_s <= 10.0 for f in a) and [f.at_s for f in a] == sorted(f.at_s for f in a)
    assert all(f.target in chaos.KILLABLE for f in a if f.kind == "kill")
    plan = chaos.parse_plan("kill:controller@3,flood:map@1,stop:sim@2/1.5")
    assert [(f.kind, f.target, f.at_s, f.duration_s) for f in plan] == [
        ("flood", "map", 1.0, 0.0), ("stop", "sim", 2.0, 1.5), ("kill", "controller", 3.0, 0.0)]


def test_bad_options_are_input_errors():
    from wolfnav.errors import InputError

    for text in ("kill:sim@1", "explode@1", "flood:nokey@1", "kill@soon"):
        with pytest.raises(InputError):
            chaos.parse_plan(text)
    with pytest.raises(InputError):
        chaos.parse_kinds("kill,meteor")
    with pytest.raises(InputError):
        chaos.parse_rates("0,-1")


def test_garbage_is_dropped_by_the_codec_or_is_a_semantic_absurdity():
    from wolfnav import topics
    from wolfnav.schemas import codec

    rng = np.random.default_rng(0)
    for key in topics.TOPICS:
        for _ in range(30):
            kind, payload = chaos_payloads.garbage(rng, key, 1.0)
            try:
                codec.decode(topics.type_of(key), payload)
            except codec.DecodeError:
                continue
            # what decodes is either absurd on purpose or, rarely, another type's bytes that parse
            assert kind in ("absurd", "wrong_type"), (key, kind)
    grid = codec.decode("nav_msgs/msg/OccupancyGrid", chaos_payloads.bad_grid(rng, 0.0))
    assert grid.info.width * grid.info.height != len(grid.data)


@pytest.fixture
def no_leftovers():
    yield
    chaos.stop_leftovers()


@pytest.mark.process
def test_two_lockstep_runs_with_a_flood_and_a_kill(tmp_path, no_leftovers):
    p = argparse.ArgumentParser()
    chaos.add_arguments(p)
    args = p.parse_args(["--runs", "2", "--rate", "0", "--plan", "flood:map@1,kill:controller@3",
                         "--timeout", "40", "--out", str(tmp_path)])
    code = chaos.main(args)
    (out,) = tmp_path.glob("chaos-*.json")
    doc = json.loads(out.read_text())
    assert out.with_suffix(".txt").read_text().startswith("chaos on paper-s1")
    assert len(doc["runs"]) == 2
    for run in doc["runs"]:
        assert "error" not in run, run["error"]
        kill = next(f for f in run["faults"] if f["kind"] == "kill")
        assert kill["injected_sim_s"] is not None and "SIGKILL controller" in kill["detail"]
        # the kill is seen as ours, the launcher's restart is counted, the controller came back
        (k,) = run["kills"]
        assert k["service"] == "controller" and k["recovered"] and k["recover_s"] > 0
        assert run["restarts"].get("controller", 0) >= 1
        killed = [d for d in run["deaths"] if d["service"] == "controller" and d["cause"] == "kill"]
        assert len(killed) == 1 and killed[0]["status"] == -9
        # a death from the flood (the planner, while map checks are missing) is told with its traceback
        for d in run["deaths"]:
            assert d["cause"] in ("kill", "input"), d
            if d["cause"] == "input":
                assert d["traceback"] and d["after_fault"].startswith("flood:map@1")
                assert run["restarts"].get(d["service"], 0) >= 1
                log = Path(doc["folder"]) / f"run-{run['run']}.services" / f"{d['service']}.log"
                assert d["traceback"] in log.read_text()
        gt = run["ground_truth"]
        assert gt["known"] and run["wrong_success"] == (run["reached"] and not gt["within"])
    assert code == (1 if doc["findings"] else 0)
    assert doc["totals"]["kills"] == 2 and doc["totals"]["kills_recovered"] == 2


def test_a_launcher_that_died_from_input_is_reported(tmp_path):
    ctx = chaos.RunContext(5, 0.0, 5, "paper-s1", tmp_path, [_fault("flood", 1.0, "sim/status")])
    ctx.services_dir.mkdir()
    obs = {"stdout": "", "launcher_log": "13:00 launcher INFO all services up\n" + FATAL, "incarnations": [],
           "kills": [], "stopped": [], "hung": False, "state_missing": False, "exit_code": 1, "wall_s": 3.0}
    report = chaos.assess(ctx, obs, (10.0, 10.0), 0.25)
    (death,) = report["deaths"]
    assert death["service"] == "launcher" and death["cause"] == "input"
    assert report["error"] == "launcher: RuntimeError: planner loop failed"
    assert not report["reached"] and not report["wrong_success"] and report["ground_truth"] == {"known": False}
    assert any("launcher DIED FROM INPUT" in line for line in chaos.findings(report))
