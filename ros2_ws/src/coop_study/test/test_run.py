"""Running studies: the same rows (bitwise) in this process, on two local
workers and on a local Ray cluster; a killed run resumed gives the same
file; unreachable variants carry their code; maps."""
import math
import os
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest

from coop_study.plot import plot
from coop_study.run import run
from coop_study.study import load_study
from conftest import CONFIG_DIR


@pytest.fixture(scope="module")
def reference(tmp_path_factory, config):
    path = tmp_path_factory.mktemp("ref") / "small.yaml"
    from conftest import SMALL
    path.write_text(SMALL)
    study = load_study(path, CONFIG_DIR)
    out = tmp_path_factory.mktemp("loop")
    return study, run(study, out, workers=1, config=config, progress=False), path


def test_rows_and_their_outcomes(reference):
    study, results, _ = reference
    rows = pq.read_table(results).to_pylist()
    assert [r["id"] for r in rows] == [v.id for v in study.variants]
    far = [r for r in rows if r["goal.y"] == 1.3]
    assert len(far) == 2 and all(not r["success"] and r["error"] == "UNREACHABLE" and r["message"] for r in far)
    ok = [r for r in rows if r["success"]]
    assert len(ok) == 4 and all(r["T"] > 0 and r["peak_torque_ratio"] <= 1 + 1e-9 and r["binding"] for r in ok)
    assert all(0.01 <= r["min_clearance"] < 1.0 and " | " in r["closest_pair"] for r in ok)   # demo has geometry
    assert all(math.isnan(r["min_clearance"]) and r["closest_pair"] == "" for r in far)
    assert "plan_time_s" not in pq.read_schema(results).names
    timings = pq.read_table(results.parent / "timings.parquet").to_pylist()
    assert [t["id"] for t in timings] == [r["id"] for r in rows] and all(t["plan_time_s"] > 0 for t in timings)


def test_two_local_workers_give_the_same_file(reference, tmp_path, config):
    study, results, _ = reference
    other = run(study, tmp_path, workers=2, config=config, progress=False)
    assert other.read_bytes() == results.read_bytes()


def test_ray_on_a_local_cluster_gives_the_same_file(reference, tmp_path, config):
    study, results, _ = reference
    other = run(study, tmp_path, ray="local", num_cpus=2, config=config, progress=False)
    assert other.read_bytes() == results.read_bytes()
    workers = {t["worker"] for t in pq.read_table(tmp_path / "timings.parquet").to_pylist()}
    assert f":{os.getpid()}" not in " ".join(workers)          # planned by Ray's workers, not here


def test_a_killed_run_resumes_without_redoing_finished_rows(reference, tmp_path, config):
    study, results, path = reference
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "coop_study", "run", str(path), "--out", str(out),
                             "--workers", "1", "--no-progress", "--flush-every", "1",
                             "--config-dir", str(CONFIG_DIR)], env=os.environ.copy())
    deadline = time.monotonic() + 120
    while len(list((out / "parts").glob("part-*.parquet"))) < 2 and time.monotonic() < deadline:
        assert proc.poll() is None, "the run ended before it could be killed"
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "results.parquet").exists()
    again = run(study, out, workers=1, config=config, progress=False)
    assert again.read_bytes() == results.read_bytes()
    workers = [t["worker"] for t in pq.read_table(out / "timings.parquet").to_pylist()]
    assert sum(w.endswith(f":{proc.pid}") for w in workers) >= 2        # the killed run's rows were kept


def test_a_folder_holds_one_study(reference, tmp_path, config):
    study, _, _ = reference
    run(study, tmp_path, workers=1, config=config, progress=False)
    other = load_study(CONFIG_DIR / "studies" / "demo_object_mass.yaml", CONFIG_DIR)
    from coop_dynamics.system import ConfigError
    with pytest.raises(ConfigError, match="holds the results of another study"):
        run(other, tmp_path, workers=1, config=config, progress=False)


def test_maps_and_summary(reference):
    _, results, _ = reference
    paths = plot(results.parent)
    assert {p.name for p in paths} == {"map.png", "summary.md"}
    text = (results.parent / "summary.md").read_text()
    assert "| UNREACHABLE | 2 |" in text and "| planned | 4 |" in text


def test_the_suites_studies_load(config):
    for f in sorted((CONFIG_DIR / "studies").glob("*.yaml")):
        s = load_study(f, CONFIG_DIR)
        assert s.variants


def test_a_one_key_study_draws_T_against_it(tmp_path, config):
    """A system parameter varied (the object's mass): T against it; a heavier
    box needs more torque, and no less time."""
    path = tmp_path / "mass.yaml"
    path.write_text("study: {name: mass, scenario: demo, max_iterations: 60, vary: {object.mass: {values: [2.0, 12.0]}}}")
    study = load_study(path, CONFIG_DIR)
    results = run(study, tmp_path / "out", workers=1, config=config, progress=False)
    rows = pq.read_table(results).to_pylist()
    assert all(r["success"] for r in rows)
    assert rows[1]["peak_torque_ratio"] > 1.5 * rows[0]["peak_torque_ratio"]
    # demo's torques do not bind, so both masses reach the same optimum; the heavier one's T came out
    # 1.5e-14 s lower on CI's machine (rounding of the other rows along the SQP's path): no less time
    # up to rounding, 1e-12 of T
    assert rows[1]["T"] >= rows[0]["T"] * (1 - 1e-12)
    assert {p.name for p in plot(results.parent)} == {"T.png", "summary.md"}


def test_parts_are_merged_and_read_once(reference, tmp_path, config, monkeypatch):
    """With a part per row and a merge every 4 parts, the rows are all there once."""
    from coop_study import store
    monkeypatch.setattr(store, "COMPACT_PARTS", 4)
    study, results, _ = reference
    again = run(study, tmp_path, workers=1, config=config, progress=False)
    assert again.read_bytes() == results.read_bytes()
    assert len(list((tmp_path / "parts").glob("part-*.parquet"))) < len(study.variants)
