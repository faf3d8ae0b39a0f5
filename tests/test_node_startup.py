"""Every node refuses a bad configuration the same way: status 2 and one
line naming the node, the file and the key (coop_dynamics.node_main)."""
import subprocess
import sys

import pytest

from conftest import REPO, node_env


@pytest.mark.parametrize("module", ["coop_dynamics.node", "coop_planner.node", "coop_sim.node", "coop_scene.node"])
def test_a_bad_configuration_ends_a_node_with_status_2_and_the_reason(module, tmp_path):
    (tmp_path / "schema").mkdir()
    (tmp_path / "schema" / "system.schema.yaml").write_text((REPO / "config" / "schema" / "system.schema.yaml").read_text())
    (tmp_path / "systems").mkdir()
    (tmp_path / "systems" / "x.yaml").write_text("system: {name: x}\n")
    r = subprocess.run([sys.executable, "-m", module, "--ros-args", "-p", f"config_dir:={tmp_path}"],
                       env=node_env(), capture_output=True, text=True, timeout=60)
    out = r.stdout + r.stderr
    assert r.returncode == 2, out
    assert module.split(".")[0] in out and "x.yaml: system: 'planar' is required but missing" in out
    assert "Traceback" not in out


def test_a_node_asked_with_sigusr1_prints_every_threads_stack_and_serves_on(tmp_path):
    """What a hung node was doing: SIGUSR1 dumps its threads' stacks into its
    log (the process helpers send it before they kill a node that does not
    stop); the node goes on and stops normally after."""
    import signal
    import time
    from conftest import NodeProcess
    node = NodeProcess("coop_sim.node", tmp_path)
    try:
        node.wait_for("ready:", 60)
        node.proc.send_signal(signal.SIGUSR1)
        node.wait_for("coop_sim/node.py", 20)       # the dump comes in pieces: wait for its node frames
        assert "Thread 0x" in node.output() and node.proc.poll() is None
        time.sleep(0.5)
        assert node.proc.poll() is None
    finally:
        node.stop()
    assert node.proc.returncode == 0, node.output()[-2000:]
