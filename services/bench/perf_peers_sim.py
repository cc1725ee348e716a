"""Perf part `peers_sim`: wolfnav's simulator beside IR-SIM (`ir-sim`) on the same world, same process.

The world is paper-s2's bounds, start and eight static discs (its one moving box left out, so that
both simulators hold exactly the same shapes), the bounds as walls, a 360-beam lidar of 8 m on the
robot. Rows: one scan (wolfnav: Sim.scan; IR-SIM: its robot's Lidar2D.step, what its env.step calls)
and the real-time factor driving a constant command with a scan every 0.1 s (wolfnav: 0.01 s pymunk
physics; IR-SIM: its own 0.1 s step, headless).
"""
from __future__ import annotations

import dataclasses
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from wolfnav.bench import peers
from wolfnav.bench.report import percentiles

COMMAND = (0.15, 0.5)  # m/s, rad/s: a 0.3 m circle round the start, clear of walls and discs: no
# contacts, which the two simulators resolve differently (pymunk pushes back, IR-SIM here passes through)


def world():
    """paper-s2 with its static discs only."""
    from wolfnav.world.scenario import load_scenario

    s = load_scenario("paper-s2")
    return dataclasses.replace(s, obstacles=tuple(o for o in s.obstacles if o.kind == "circle" and not o.moving))


def irsim_yaml(s, beams: int, range_max: float) -> str:
    """The same world in IR-SIM's YAML: circles, four wall segments, a diff-drive disc with a lidar."""
    xmin, ymin, xmax, ymax = s.bounds
    walls = [[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax], [xmin, ymin]]
    heading = s.robot.start_heading_rad
    if heading is None:
        heading = math.atan2(s.robot.goal[1] - s.robot.start[1], s.robot.goal[0] - s.robot.start[0])
    lines = [
        "world:", f"  width: {xmax - xmin}", f"  height: {ymax - ymin}", f"  offset: [{xmin}, {ymin}]",
        "  step_time: 0.1", "  sample_time: 0.1", "  collision_mode: 'unobstructed'",
        "robot:", "  - kinematics: {name: 'diff'}", f"    shape: {{name: 'circle', radius: {s.robot.radius_m}}}",
        f"    state: [{s.robot.start[0]}, {s.robot.start[1]}, {heading}]",
        f"    goal: [{s.robot.goal[0]}, {s.robot.goal[1]}, 0]",
        "    sensors:", "      - name: 'lidar2d'", "        range_min: 0.05", f"        range_max: {range_max}",
        f"        angle_range: {2 * math.pi}", f"        number: {beams}",
        "obstacle:", f"  - shape: {{name: 'linestring', vertices: {walls}}}", "    state: [0, 0, 0]",
    ]
    for o in s.obstacles:
        lines += [f"  - shape: {{name: 'circle', radius: {o.radius_m}}}", f"    state: [{o.center[0]}, {o.center[1]}, 0]"]
    return "\n".join(lines) + "\n"


def measure(quick: bool = False) -> list[dict]:
    from wolfnav.sim2d.world import STEP_S, Sim

    irsim, why = peers.load("ir-sim")
    s = world()
    n, sim_s = (100, 10.0) if quick else (1000, 60.0)
    rows = []

    sim = Sim(s, seed=0)
    beams, range_max = len(sim.lidar.angles), float(sim.lidar.range_max_m)
    ours = []
    for _ in range(n):
        t0 = time.perf_counter()
        sim.scan()
        ours.append(time.perf_counter() - t0)
    sim = Sim(s, seed=0)
    per_scan = int(round(sim.lidar.scan_period_s / STEP_S))
    t0 = time.perf_counter()
    for k in range(int(round(sim_s / STEP_S))):
        if k % per_scan == 0:
            sim.set_command(*COMMAND)
            sim.scan()
        sim.step()
    rtf_ours = sim_s / (time.perf_counter() - t0)
    po = percentiles(ours)
    rows.append({"metric": f"wolfnav scan {beams} beams (paper-s2 discs)", "median": po["median"], "p99": po["p99"],
                 "unit": "µs", "target": "", "note": f"n={po['n']}"})
    rows.append({"metric": "wolfnav real-time factor (paper-s2 discs)", "value": rtf_ours, "unit": "x", "target": "",
                 "note": f"{sim_s:g} sim s, 0.01 s physics, a scan every {sim.lidar.scan_period_s:g} s"})
    if irsim is None:
        return [peers.skipped("ir-sim", why), *rows]

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "paper_s2_discs.yaml"
        path.write_text(irsim_yaml(s, beams, range_max))
        env = irsim.make(str(path), display=False, headless=True, log_level="ERROR")
        robot = env.robot
        theirs = []
        for _ in range(n):
            t0 = time.perf_counter()
            robot.lidar.step(robot.state)
            theirs.append(time.perf_counter() - t0)
        action = np.array([[COMMAND[0]], [COMMAND[1]]])
        steps = int(round(sim_s / env.step_time))
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(action)
        rtf_theirs = steps * env.step_time / (time.perf_counter() - t0)
        env.end(0)
    pt = percentiles(theirs)
    rows.append({"metric": f"peer IR-SIM scan {beams} beams", "median": pt["median"], "p99": pt["p99"], "unit": "µs",
                 "target": "", "note": f"n={pt['n']}; x{pt['median'] / po['median']:.1f} wolfnav's median"})
    rows.append({"metric": "peer IR-SIM real-time factor", "value": rtf_theirs, "unit": "x", "target": "",
                 "note": f"{sim_s:g} sim s, its 0.1 s step with a scan each; wolfnav x{rtf_ours / rtf_theirs:.1f} faster"})
    return rows
