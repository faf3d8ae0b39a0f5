"""System-test fixtures: real node processes on this run's private ROS domain,
and an rclpy client node to talk to them."""
import contextlib
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

REPO = pathlib.Path(__file__).resolve().parents[1]


def node_env():
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", "42")   # 0-101: DDS ports below Linux's ephemeral range
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["COOP_CONFIG_DIR"] = str(REPO / "config")
    env["PYTHONUNBUFFERED"] = "1"
    return env


class NodeProcess:
    """A node started as its own process; its output goes to a log file."""

    def __init__(self, module, log_dir, *ros_args):
        self.log_path = pathlib.Path(log_dir) / f"{module.replace('.', '_')}.log"
        self.log = open(self.log_path, "w")
        cmd = [sys.executable, "-m", module]
        if ros_args:
            cmd += ["--ros-args", *ros_args]
        self.proc = subprocess.Popen(cmd, env=node_env(), stdout=self.log, stderr=subprocess.STDOUT)

    def output(self):
        self.log.flush()
        return self.log_path.read_text()

    def wait_for(self, text, timeout=30.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if text in self.output():
                return
            if self.proc.poll() is not None:
                raise RuntimeError(f"node exited ({self.proc.returncode}):\n{self.output()}")
            time.sleep(0.05)
        raise TimeoutError(f"{text!r} not seen in {timeout} s:\n{self.output()}")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()


@contextlib.contextmanager
def planner_and_dynamics(log_dir, *planner_args):
    """A planning node (with ``planner_args``: --ros-args) and a dynamics node, both ready."""
    planner = NodeProcess("coop_planner.node", log_dir, *planner_args)
    dynamics = NodeProcess("coop_dynamics.node", log_dir)
    try:
        planner.wait_for("ready:")
        dynamics.wait_for("ready:")
        yield planner, dynamics
    finally:
        planner.stop()
        dynamics.stop()


@pytest.fixture(scope="session")
def ros_client():
    """An rclpy node spun in a background thread."""
    os.environ.update({k: v for k, v in node_env().items() if k.startswith("ROS_")})
    rclpy.init()
    node = rclpy.create_node("coop_test_client")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    thread = threading.Thread(target=_spin, args=(executor,), daemon=True)
    thread.start()
    yield node
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()


def _spin(executor) -> None:
    """``executor.spin``, carried on past rclpy's race of an entity destroyed
    by a test while the spin thread builds its wait set (InvalidHandle from
    the entity's QoS event handler): the shared client must outlive it, or
    every later test that uses it waits for answers in vain (seen once in
    CI: 11 tests after test_a_plan_nobody_subscribes_to_says_so)."""
    from rclpy._rclpy_pybind11 import InvalidHandle
    while True:
        try:
            executor.spin()
            return
        except InvalidHandle:
            continue


@pytest.fixture(scope="session")
def demo_run(tmp_path_factory):
    """The pipeline `make demo` runs (a smaller budget), once per session: rows, bag, report."""
    from coop_bringup import demo
    return demo.run(max_iterations=15, runs_dir=tmp_path_factory.mktemp("runs"), out=lambda *_: None)


# what Fast DDS's service logs when it drops a response: the client's response reader was not matched
# within 100 ms of the reply (discovery under load: ros2/ros2#1253, rmw_fastrtps#704)
DROPPED_RESPONSE = "client will not receive response"


RESEND_AFTER = 5.0     # s without an answer, once a drop is logged, before the request is asked for again


def call(client, req, timeout=60.0, server=None):
    """The response to a service request within timeout s (the system
    tests' one service call). With ``server`` (the node's NodeProcess):
    once its log shows a response its rmw dropped (the reply path was not
    matched yet), the request is asked for again, and again every
    RESEND_AFTER s without an answer; any request's answer counts. CI's
    run of b99af88 lost the first response of a planner started in its
    own namespace this way; the run of c2ca59b lost the one asked for
    again 0.5 s later as well, without a second drop in the log. Without a
    logged drop, a missing answer fails."""
    dropped = server.output().count(DROPPED_RESPONSE) if server is not None else 0
    futures, asked = [client.call_async(req)], None
    answered = lambda: next((f for f in futures if f.done()), None)      # noqa: E731
    end = time.monotonic() + timeout
    while answered() is None and time.monotonic() < end:
        wait_until(lambda: answered() is not None, 0.5, period=0.002)
        now = time.monotonic()
        if server is not None and answered() is None and server.output().count(DROPPED_RESPONSE) > dropped \
                and (asked is None or now - asked >= RESEND_AFTER):
            futures.append(client.call_async(req))
            asked = now
    done = answered()
    assert done is not None, "no answer within the budget"
    return done.result()


def wait_until(predicate, timeout=20.0, period=0.02):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(period)
    return False
