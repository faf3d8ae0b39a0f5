"""The suite's nodes as child processes, each logging to a file."""
from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import time

from coop_dynamics import names

NODES = {"recorder": "coop_record.recorder", "dynamics": "coop_dynamics.node", "planner": "coop_planner.node",
         "sim": "coop_sim.node", "scene": "coop_scene.node"}


class NodeProcess:
    """A node started as its own process (``python -m module --ros-args ...``)."""

    def __init__(self, name: str, log_dir: pathlib.Path, ros_args=(), env=None):
        self.name = name
        self.log_path = pathlib.Path(log_dir) / f"{name}.log"
        self.log = open(self.log_path, "w")
        cmd = [sys.executable, "-m", NODES.get(name, name), "--ros-args"]
        root = (os.environ if env is None else env).get("COOP_ROOT", ".")
        params = pathlib.Path(root) / "config" / "coop.params.yaml"
        if params.is_file():
            cmd += ["--params-file", str(params)]
        cmd += list(ros_args)
        e = dict(os.environ if env is None else env)
        e["PYTHONUNBUFFERED"] = "1"
        self.proc = subprocess.Popen(cmd, env=e, stdout=self.log, stderr=subprocess.STDOUT)

    def output(self) -> str:
        if not self.log.closed:
            self.log.flush()
        return self.log_path.read_text()

    def wait_for(self, text: str, timeout: float = 60.0) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if text in self.output():
                return
            if self.proc.poll() is not None:
                raise RuntimeError(f"{self.name} exited with status {self.proc.returncode}; its log:\n"
                                   + self.output()[-3000:])
            time.sleep(0.05)
        raise TimeoutError(f"{self.name}: {text!r} not seen within {timeout:.0f} s; its log:\n" + self.output()[-3000:])

    def stop(self, timeout: float = 15.0) -> int:
        """SIGINT (SIGTERM when this process ignores SIGINT, as a background
        job does: the node inherited that), then, if it does not exit, SIGUSR1
        (every node dumps its threads' stacks into its log: ``node_main``)
        and SIGKILL; returns the exit status."""
        if self.proc.poll() is None:
            ignored = signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            self.proc.send_signal(signal.SIGTERM if ignored else signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:       # hung: its threads' stacks into its log, then kill it
                self.proc.send_signal(signal.SIGUSR1)
                time.sleep(1.0)
                self.proc.kill()
                self.proc.wait()
        self.log.close()
        return self.proc.returncode


# topics whose first messages must not be missed: requests wait until the
# recorder has subscribed to them (graph discovery takes a few seconds)
KEY_TOPICS = (names.PLAN_SUMMARY, names.OBJECT_PATH, names.DYNAMICS,
              f"{names.PLAN_SERVICE}/_service_event", f"{names.PLAN_SERVICE}/_action/feedback")
# and, where the simulation runs, its own (a clean clone's system test at a loaded minute: the
# recorder took /coop/sim/object_pose 0.8 s after the first plan's execution, whose report then had
# no simulated.png)
SIM_KEY_TOPICS = (names.SIM_OBJECT_POSE, names.SIM_TRACKING)


def wait_recorded(recorder: NodeProcess, topics=KEY_TOPICS, timeout: float = 60.0) -> None:
    """Wait until the recorder's log says it records each topic."""
    for t in topics:
        recorder.wait_for(f"recording {t} ", timeout)


def wait_subscribed(planner: NodeProcess, matched: str, at_least: int, timeout: float = 60.0) -> None:
    """Until the planner's log says every arm's trajectory publisher has
    matched at least ``at_least`` subscriptions (its ``matched`` line,
    ``coop_dynamics.matching``): plans published before a node matched
    reach it only as the last one latched."""
    from coop_dynamics.matching import last_counts
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        counts = last_counts(planner.output(), matched)
        if counts and min(counts.values()) >= at_least:
            return
        time.sleep(0.05)
    raise TimeoutError(f"the planner's trajectory publishers did not match {at_least} subscribers each within "
                       f"{timeout:.0f} s (last counts: {last_counts(planner.output(), matched)})")
