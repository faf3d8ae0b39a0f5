"""Shared fixtures: the configuration, chains, and smooth closed-chain trajectories."""
import pathlib

import pytest

import numpy as np

from coop_dynamics import trajectories
from coop_dynamics.coordinates import Coordinates
from coop_dynamics.model import build_chain
from coop_dynamics.loading import load_config

REPO = pathlib.Path(__file__).resolve().parents[4]
CONFIG_DIR = REPO / "config"


@pytest.fixture(scope="session")
def config():
    return load_config(CONFIG_DIR)


def planar_poses(c):
    """(N, 4, 4) object poses from (N, 3) planar coordinates x, y, yaw."""
    return Coordinates(True, True).poses(np.asarray(c, dtype=float))

# seed example 3: the straight line from start to goal passes within arm 2's
# inner workspace limit; the planner routes around it, the tests go 40 % of the way
REACH = {"seed_example3": 0.4}


def smooth_trajectory(chain, scenario, reach=None, **kw):
    return trajectories.smooth_trajectory(chain, scenario, reach=REACH.get(scenario.name, 1.0) if reach is None else reach, **kw)


# one representative scenario per preset system
PRESET_SCENARIOS = ["seed_example1", "seed_example2", "seed_example3", "demo",
                    "ur5_box_lift_turn", "baxter_box_transfer"]


@pytest.fixture(params=PRESET_SCENARIOS)
def preset(request, config):
    scenario = config.scenarios[request.param]
    return build_chain(config.system_of(request.param)), scenario
