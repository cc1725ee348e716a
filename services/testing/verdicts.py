"""What a run did, from its recording alone, as test verdicts with messages that say what happened.

    v = verdict("run.mcap")                       # or a read Log, or a stopped Launch
    v.reached, v.time_s, v.path_length_m, v.min_clearance_m, v.contacts   # contacts: [(t, what)]
    assert_reached("run.mcap", within_s=30)       # AssertionError: "not reached: 2.31 m from the goal ..."
    assert_no_contact("run.mcap")                 # AssertionError: "contact with obstacle 3 at t = 12.40 s ..."
    assert_no_contact(v)                          # each assert_* takes a Verdict too: the log is judged once

Only the simulator's ground truth counts (wolfnav.bench.judge, which the navigation benchmark uses):
odom for the pose, sim/status and the sim's rosout lines for contacts, sim/obstacles for clearance;
reached is the first goal claim of sim/status that the odom of its stamp confirms
(wolfnav.report.metrics). The scenario for the robot's radius and the walls is the recording's
`scenario` metadata unless given.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wolfnav.bench import judge as judging


@dataclass
class Verdict:
    reached: bool
    time_s: float | None  # sim seconds from the first movement to the goal (or to the end)
    path_length_m: float | None
    min_clearance_m: float | None  # robot edge to the nearest obstacle (walls not counted)
    contacts: list[tuple[float, Any]]  # (sim time [s], obstacle index or "wall") of each contact
    distance_to_goal_m: float | None  # at the last sim/status
    sim_end_s: float  # the last sim/status stamp
    details: dict = field(default_factory=dict, repr=False)  # judge()'s whole verdict

    def describe(self) -> str:
        """One line: what the run did."""
        if self.reached:
            head = f"reached in {self.time_s:.2f} s of sim time"
        else:
            d = self.distance_to_goal_m
            head = (f"not reached: {d:.2f} m from the goal" if d is not None else "not reached") + \
                   f" at the end (t = {self.sim_end_s:.2f} s)"
        clear = "n/a" if self.min_clearance_m is None else f"{self.min_clearance_m:.3f} m"
        path = "n/a" if self.path_length_m is None else f"{self.path_length_m:.2f} m"
        text = f"{head}, path {path}, least clearance {clear}, {len(self.contacts)} contact(s)"
        if self.contacts:
            text += "; first: " + judging.describe(self.details)
        return text


def _log_of(source):
    from wolfnav.logs.reader import Log, read_log
    if isinstance(source, Log):
        return source
    if hasattr(source, "recording"):  # a Launch
        return source.recording()
    return read_log(Path(source))


def verdict(source, scenario=None) -> Verdict:
    """The verdict of a recording (a path, a Log or a stopped Launch); see the module docstring."""
    from wolfnav.world.scenario import load_scenario
    log = _log_of(source)
    if scenario is None:
        name = log.meta.get("scenario")
        if not name:
            raise ValueError(f"{log.path}: no `scenario` in its metadata; pass scenario=")
        scenario = load_scenario(name)
    elif isinstance(scenario, (str, Path)):
        scenario = load_scenario(str(scenario))
    v = judging.judge(log, scenario, shortest_m=None, timeout_s=math.inf)
    return Verdict(reached=v["reached"], time_s=v["sim_time_s"], path_length_m=v["path_length_m"],
                   min_clearance_m=v["min_clearance_m"], contacts=judging.contacts(log),
                   distance_to_goal_m=v["distance_to_goal_m"], sim_end_s=v["sim_end_s"], details=v)


def _verdict(source, scenario) -> Verdict:
    return source if isinstance(source, Verdict) else verdict(source, scenario)


def assert_reached(source, within_s: float | None = None, scenario=None) -> Verdict:
    """The robot reached the goal (within `within_s` sim seconds of starting to move, if given)."""
    v = _verdict(source, scenario)
    assert v.reached, v.describe()
    if within_s is not None:
        assert v.time_s is not None and v.time_s <= within_s, f"{v.describe()}: later than within_s={within_s:g}"
    return v


def assert_no_contact(source, scenario=None) -> Verdict:
    """The sim reported no contact of the robot with anything."""
    v = _verdict(source, scenario)
    if v.contacts:
        others = "" if len(v.contacts) == 1 else f" (and {len(v.contacts) - 1} more, at t = " + \
            ", ".join(f"{t:.2f}" for t, _ in v.contacts[1:6]) + " s)"
        raise AssertionError(judging.describe(v.details) + others)
    return v


def assert_clearance(source, at_least_m: float, scenario=None) -> Verdict:
    """The robot's edge stayed at least `at_least_m` from every obstacle."""
    v = _verdict(source, scenario)
    assert v.min_clearance_m is not None, f"no clearance to judge (no odom or no sim/obstacles): {v.describe()}"
    assert v.min_clearance_m >= at_least_m, \
        f"least clearance {v.min_clearance_m:.3f} m, under at_least_m={at_least_m:g}: {v.describe()}"
    return v


def assert_path_length(source, at_most_m: float, scenario=None) -> Verdict:
    """The path driven (to the goal, or all of it) was at most `at_most_m` long."""
    v = _verdict(source, scenario)
    assert v.path_length_m is not None, f"no path to judge (no odom): {v.describe()}"
    assert v.path_length_m <= at_most_m, \
        f"path {v.path_length_m:.2f} m, over at_most_m={at_most_m:g}: {v.describe()}"
    return v
