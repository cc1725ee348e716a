"""Closed loop, chaos run 41's contact: the idwa core on the sim2d base, each command applied late.

From run 41's state at sim 24.12 s (paper-s1, plan 6) the robot rides the admissibility boundary at
1.5 m/s and then finds nothing admissible for about 35 ticks. A brake rebuilt each tick from odometry
that lags the command lost deceleration and curvature and hit obstacle 2 (the disc at (3, 6.5)); the
committed brake (services/controller/core.py) stops short of it with the command 0 to 40 ms late.
"""
from __future__ import annotations

import numpy as np
import pytest

from wolfnav.controller import Input, Scan
from wolfnav.controller.core import Status, make_controller
from wolfnav.sim2d.world import Sim
from wolfnav.world.scenario import load_scenario

PLAN6 = [(3.64, 2.51), (5.13, 3.36), (6.81, 4.77), (7.69, 5.70), (8.64, 6.70), (9.59, 8.84), (10.0, 10.0)]


def drive(latencies_ms):
    """Each tick: scan → step → L ms of the old command → the new command for the rest of the 0.1 s."""
    sc = load_scenario("paper-s1")
    sim = Sim(sc)
    sim._pose = (3.530, 2.649, 2.192)  # run 41 at 24.12 s (odometry)
    sim.base.v, sim.base.w = 1.496, -0.524
    sim.base.set_command(1.496, -0.524, 0.0)
    ctrl = make_controller("idwa")
    lid = sc.lidar
    braked, clearance = 0, []
    for ms in latencies_ms:
        scan = Scan(np.asarray(sim.scan(), float), -lid.fov_rad / 2, lid.fov_rad / lid.beams,
                    lid.range_min_m, lid.range_max_m, sim.t)
        out = ctrl.step(Input(sim.t, sim.pose, sim.velocity, scan, (10.0, 10.0), np.array(PLAN6)))
        braked += out.status == Status.NO_ADMISSIBLE
        n = int(round(ms / 10.0))
        sim.advance(n * 0.01)
        sim.set_command(out.v, out.w)
        sim.advance((10 - n) * 0.01)
        clearance.append(sim.clearance_m())
        if sim.collisions or (braked and out.v == 0.0 and sim.velocity[0] == 0.0):
            break
    return sim, braked, min(clearance)


@pytest.mark.parametrize("latencies_ms", [[20] * 60, [0, 30] * 30], ids=["20ms", "0-30ms"])
def test_no_admissible_brake_stops_short_of_the_disc_with_late_commands(latencies_ms):
    sim, braked, clearance = drive(latencies_ms)
    assert braked >= 20  # the no-admissible brake did the stopping
    assert sim.collisions == []
    assert sim.velocity[0] == 0.0 and clearance > 0.05
