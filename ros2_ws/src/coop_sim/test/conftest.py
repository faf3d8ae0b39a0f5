"""Shared fixtures: the configuration, a planner, and plans executed in the simulation."""
import functools
import pathlib

import pytest

from coop_dynamics.loading import load_config
from coop_planner.planner import PlanRequest, Planner

REPO = pathlib.Path(__file__).resolve().parents[4]


@pytest.fixture(scope="session")
def config():
    return load_config(REPO / "config")


@pytest.fixture(scope="session")
def planner(config):
    return Planner(config)


@pytest.fixture(scope="session")
def plan_of(planner):
    """plan_of(scenario, mode=None): the scenario's default plan (efforts
    filled), planned once per session."""
    @functools.lru_cache(maxsize=None)
    def plan(scenario: str, mode: str | None = None):
        return planner.plan(PlanRequest(scenario=scenario, mode=mode, effort=True))
    return plan
