"""A study through the running planning node (``--node``): each variant a
PlanTransfer call; the rows agree with the library's, unreachable goals
carry their code, and a study that changes the system is refused."""
import math
import subprocess
import sys

import pyarrow.parquet as pq
import pytest

from coop_dynamics import names
from coop_dynamics.loading import load_config

from coop_dynamics.system import ConfigError
from coop_study.node_client import node_backend
from coop_study.run import run
from coop_study.study import load_study
from conftest import REPO, NodeProcess, node_env

STUDY = """
study:
  name: node_small
  scenario: demo
  max_iterations: 10
  vary:
    goal.x: {values: [0.0, 0.2]}
    goal.y: {values: [0.55, 1.3]}
"""


@pytest.fixture(scope="module")
def planner(tmp_path_factory):
    node = NodeProcess("coop_planner.node", tmp_path_factory.mktemp("study_node"))
    try:
        node.wait_for("ready:")
        yield node
    finally:
        node.stop()


def test_a_study_through_the_planning_node(planner, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(STUDY)
    config = load_config(REPO / "config")
    study = load_study(path, REPO / "config")
    r = subprocess.run([sys.executable, "-m", "coop_study", "run", str(path), "--out", str(tmp_path / "node"),
                        "--node", "--no-progress"], env=node_env(), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    via_node = pq.read_table(tmp_path / "node" / "results.parquet").to_pylist()
    here = pq.read_table(run(study, tmp_path / "lib", workers=1, config=config, progress=False)).to_pylist()
    assert [x["id"] for x in via_node] == [x["id"] for x in here]
    for a, b in zip(via_node, here):
        assert a["success"] == b["success"] and a["error"] == b["error"]
        if a["success"]:
            assert a["T"] == pytest.approx(b["T"], rel=1e-6) and a["binding"] == b["binding"]
            assert a["peak_torque_ratio"] == pytest.approx(b["peak_torque_ratio"], rel=1e-3)
            assert a["min_clearance"] == pytest.approx(b["min_clearance"], rel=1e-6)
            assert a["closest_pair"] == b["closest_pair"]
        else:
            assert a["error"] == "UNREACHABLE" and math.isnan(a["T"])
    workers = {t["worker"] for t in pq.read_table(tmp_path / "node" / "timings.parquet").to_pylist()}
    assert workers == {names.PLAN_SERVICE}


def test_a_study_that_changes_the_system_is_refused():
    with pytest.raises(ConfigError, match="change the system"):
        next(node_backend(None, {"scenario": "demo"}, ("object.mass",), []))
