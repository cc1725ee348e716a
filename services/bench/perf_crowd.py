"""Perf part `crowd`: the sim service's work in a world of 100,000 obstacles (issue 18 item 10).

What the sim node does per second of sim time, messages encoded as they go on the bus: 100
physics steps, 50 odom, 10 scans with their sim/status (clearance included) and 10 sim/obstacles
with every obstacle. The world: 100,000 small discs and turned boxes over 200 m x 200 m, a tenth
of them moving (constant velocity and two-point patrols), seeded. Before the fix it ran at 0.4 %
of real time (0.55 % measured in CPU time on this machine).
"""
from __future__ import annotations

import math
import time

import numpy as np

from wolfnav import topics
from wolfnav.schemas import codec
from wolfnav.world.model import Obstacle, Robot, Scenario

COUNT = 100_000
SIDE_M = 200.0


def crowd(count: int = COUNT, moving: float = 0.1, seed: int = 1) -> Scenario:
    """count obstacles (discs 0.1 m, boxes 0.2 x 0.1 m) over SIDE_M x SIDE_M, `moving` of them moving;
    the robot at (1, 1) with a free lane to its goal at (6, 1)."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(3.0, SIDE_M - 3.0, (count, 2))
    lane = (xy[:, 0] < 10.0) & (np.abs(xy[:, 1] - 1.0) < 2.0)
    xy[lane, 1] += 5.0
    angles = rng.uniform(0.0, math.pi, count)
    movers = rng.random(count) < moving
    vel = rng.uniform(-0.3, 0.3, (count, 2))
    obs = []
    for i, ((x, y), a, mv, (vx, vy)) in enumerate(zip(xy.tolist(), angles.tolist(), movers.tolist(), vel.tolist())):
        motion = {}
        if mv:
            motion = ({"waypoints": ((x, y), (x + 1.0, y)), "speed_mps": 0.3} if i % 4 == 1
                      else {"velocity": (vx, vy)})
        if i % 2:
            obs.append(Obstacle(index=i, kind="circle", center=(x, y), radius_m=0.1, **motion))
        else:
            obs.append(Obstacle(index=i, kind="box", center=(x, y), size=(0.2, 0.1), angle_rad=a, **motion))
    robot = Robot(radius_m=0.2, start=(1.0, 1.0), goal=(6.0, 1.0))
    return Scenario(name=f"crowd-{count}", description="", bounds=(0.0, 0.0, SIDE_M, SIDE_M), robot=robot,
                    obstacles=tuple(obs))


def measure(quick: bool) -> list[dict]:
    from wolfnav.sim2d.handler import SimHandler
    from wolfnav.sim2d.world import Sim

    sim_s = 1.0 if quick else 10.0
    t0 = time.perf_counter()
    handler = SimHandler(Sim(crowd(), seed=0))
    out = handler.start()
    setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    sent = 0
    for k in range(int(round(sim_s / handler.sim.step_s))):
        if k % handler.scan_every == 0:
            handler.on_message("cmd_vel", _cmd(0.3, 0.2))
        for key, msg in out:
            sent += len(codec.encode(topics.type_of(key), msg))
        out = handler.step()
    wall = time.perf_counter() - t0
    return [
        {"metric": f"real-time factor, sim service work ({COUNT:,} obstacles, 10% moving)", "value": sim_s / wall,
         "unit": "x", "target": ">= 0.5",
         "note": f"{sim_s:g} sim s: steps, scans, status, obstacles; {sent / sim_s / 1e6:.0f} MB/s encoded"},
        {"metric": f"set-up, {COUNT:,} obstacles (pymunk space, marker layout)", "value": setup, "unit": "s"},
    ]


def _cmd(v: float, w: float):
    from wolfnav.schemas import messages as m
    return m.TwistStamped(header=m.header(0.0, "base_link"),
                          twist=m.Twist(linear=m.Vector3(x=v, y=0.0, z=0.0), angular=m.Vector3(x=0.0, y=0.0, z=w)))
