"""Shared fixtures: the configuration, a planner, and plans made once per session."""
import pathlib

import pytest

from coop_dynamics.loading import load_config
from coop_planner.planner import Planner, PlanRequest

REPO = pathlib.Path(__file__).resolve().parents[4]
CONFIG_DIR = REPO / "config"


@pytest.fixture(scope="session")
def config():
    return load_config(CONFIG_DIR)


@pytest.fixture(scope="session")
def planner(config):
    return Planner(config)


_PLANS = {}


@pytest.fixture(scope="session")
def plan_of(planner):
    """plan_of(scenario, **request fields): plans once per distinct request."""
    def get(scenario, **kw):
        key = (scenario, tuple(sorted(kw.items())))
        if key not in _PLANS:
            _PLANS[key] = planner.plan(PlanRequest(scenario=scenario, **kw))
        return _PLANS[key]
    return get
