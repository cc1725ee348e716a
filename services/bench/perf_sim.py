"""Perf part `sim`: one lidar scan, one physics step, and the free-running real-time factor.

Targets (the simulator must never be what slows a lockstep run down):
- one 360-beam scan in a world of 20 obstacles: < 1000 µs;
- the world without a controller (constant command, 0.01 s physics, a scan every 0.1 s): > 200× real time.
"""
from __future__ import annotations

import math
import time

import numpy as np

from wolfnav.bench.report import percentiles
from wolfnav.world.model import Obstacle, Robot, Scenario
from wolfnav.world.scenario import load_scenario
from wolfnav.sim2d.world import STEP_S, Sim


def twenty_obstacles() -> Scenario:
    """paper-s2's bounds with 10 discs and 10 turned boxes, a third of them moving (seeded layout)."""
    rng = np.random.default_rng(20)
    obs = []
    for i in range(20):
        center = (float(rng.uniform(1.0, 9.0)), float(rng.uniform(1.0, 9.0)))
        motion = {}
        if i % 3 == 0:
            motion = {"velocity": (float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-0.3, 0.3)))}
        elif i % 3 == 1 and i > 10:
            motion = {"waypoints": (center, (center[0] + 1.0, center[1] - 1.0)), "speed_mps": 0.4}
        if i % 2:
            obs.append(Obstacle(index=i, kind="circle", center=center, radius_m=float(rng.uniform(0.2, 0.6)), **motion))
        else:
            obs.append(Obstacle(index=i, kind="box", center=center, size=(float(rng.uniform(0.3, 1.0)), 0.5),
                                angle_rad=float(rng.uniform(0, math.pi)), **motion))
    robot = Robot(radius_m=0.2, start=(0.0, 0.0), goal=(10.0, 10.0))
    return Scenario(name="bench-20", description="", bounds=(-1.0, -1.0, 11.0, 11.0), robot=robot, obstacles=tuple(obs))


def measure(quick: bool) -> list[dict]:
    rows = []
    sim = Sim(twenty_obstacles(), seed=0)
    n = 300 if quick else 3000
    samples = []
    for _ in range(n):
        sim.step()  # a new instant each scan (the movers are placed anew), outside the timing
        t0 = time.perf_counter()
        sim.scan()
        samples.append(time.perf_counter() - t0)
    p = percentiles(samples)
    rows.append({"metric": "scan 360 beams, 20 obstacles", "median": p["median"], "p99": p["p99"], "unit": "µs",
                 "target": "< 1000", "note": f"n={p['n']}, Sim.scan incl. placing the movers"})

    sim = Sim(load_scenario("paper-dyn-6"), seed=0)
    sim.set_command(0.6, 0.2)
    steps = []
    for _ in range(n):
        t0 = time.perf_counter()
        sim.step()
        steps.append(time.perf_counter() - t0)
    p = percentiles(steps)
    rows.append({"metric": "physics step (paper-dyn-6)", "median": p["median"], "p99": p["p99"], "unit": "µs",
                 "note": f"n={p['n']}, base + unicycle + movers + pymunk contacts"})

    sim_s = 20.0 if quick else 200.0
    for name in ("paper-dyn-6", None):
        sim = Sim(load_scenario(name) if name else twenty_obstacles(), seed=0)
        per_scan = int(round(sim.lidar.scan_period_s / STEP_S))
        t0 = time.perf_counter()
        for k in range(int(round(sim_s / STEP_S))):
            if k % per_scan == 0:
                sim.set_command(0.6, 0.2)  # a controller's rate of commands, keeping the watchdog fed
                sim.scan()
            sim.step()
        wall = time.perf_counter() - t0
        rows.append({"metric": f"real-time factor, free running ({name or 'bench-20'})", "value": sim_s / wall,
                     "unit": "x", "target": "> 200",
                     "note": f"{sim_s:g} sim s: 0.01 s physics, a scan every {sim.lidar.scan_period_s:g} s, no controller"})
    return rows
