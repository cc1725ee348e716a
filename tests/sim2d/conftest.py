"""Tiny scenarios built in code, for the sim2d tests."""
from __future__ import annotations

import pytest

from wolfnav.world.model import Lidar, Obstacle, Robot, RobotLimits, Scenario


def make_scenario(obstacles=(), bounds=(-5.0, -5.0, 5.0, 5.0), start=(0.0, 0.0), goal=(4.0, 0.0),
                  heading=None, limits=RobotLimits(), lidar=Lidar(), radius=0.2) -> Scenario:
    robot = Robot(radius_m=radius, start=start, goal=goal, start_heading_rad=heading, limits=limits)
    obs = tuple(Obstacle(index=i, **kw) for i, kw in enumerate(obstacles))
    return Scenario(name="test", description="", bounds=bounds, robot=robot, obstacles=obs, lidar=lidar)


@pytest.fixture
def scenario_factory():
    return make_scenario
