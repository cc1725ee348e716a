"""The simulator's section of a parameters file (docs/interfaces.md §8); the robot and its lidar
come from the `robot` section, the world from the scenario."""
from __future__ import annotations

from dataclasses import dataclass

from wolfnav.params import param


@dataclass(frozen=True)
class SimParams:
    lockstep_timeout_s: float = param(2.0, "lockstep: wall seconds a control tick waits for its cmd_vel",
                                      min=1e-3)
