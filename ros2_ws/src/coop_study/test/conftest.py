import pathlib

import pytest

from coop_dynamics.loading import load_config

REPO = pathlib.Path(__file__).resolve().parents[4]
CONFIG_DIR = REPO / "config"


@pytest.fixture(scope="session")
def config():
    return load_config(CONFIG_DIR)


SMALL = """
study:
  name: small
  scenario: demo
  max_iterations: 10
  max_seconds: 600          # only the iteration budget binds: the rows are bitwise the same on a loaded machine
  vary:
    goal.x: {range: [0.0, 0.2], steps: 2}
    goal.y: {values: [0.5, 0.6, 1.3]}
"""


@pytest.fixture
def small_study(tmp_path):
    """Six variants of demo's goal, two of them out of reach (y = 1.3 m)."""
    path = tmp_path / "small.yaml"
    path.write_text(SMALL)
    return path
