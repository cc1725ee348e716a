"""Tiny worlds built from the scenario dataclasses (no TOML needed)."""
import pytest

from wolfnav.world.model import Obstacle, Robot, Scenario


def make_scenario(obstacles, start=(1.0, 1.0), goal=(9.0, 9.0), bounds=(0.0, 0.0, 10.0, 10.0), radius=0.2):
    obs = tuple(Obstacle(index=i, **o) for i, o in enumerate(obstacles))
    return Scenario(name="tiny", description="", bounds=bounds, robot=Robot(radius, start, goal), obstacles=obs)


@pytest.fixture
def scenario_factory():
    return make_scenario
