"""The planning node's executor (coop_dynamics.request_executor) with real rclpy
entities on this run's private domain: a joint-state stream is taken at its
rate while requests run on the pool, two requests run at once (the node answers
the second BUSY from there), and what a request raised reaches the spin."""
import os
import subprocess
import sys
import threading
import time

import pytest
import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from coop_dynamics.request_executor import RequestExecutor
from conftest import node_env, wait_until

RATE = 200.0              # Hz: the joint-state stream
REQUEST = 1.0             # s: how long each request takes
TOPIC = "/request_executor/joint_states"


def _hold_the_gil() -> None:
    """A plan's second: Python holding the GIL for REQUEST s."""
    end = time.monotonic() + REQUEST
    while time.monotonic() < end:
        sum(i * i for i in range(1000))


@pytest.fixture
def pair():
    """A served node (a stream subscription in the default group, a slow
    service in a reentrant one) spun by RequestExecutor, and a client node
    on its own executor; both in a private context."""
    os.environ.update({k: v for k, v in node_env().items() if k.startswith("ROS_")})
    ctx = Context()
    rclpy.init(context=ctx)
    served = rclpy.create_node("request_executor_served", context=ctx)
    client = rclpy.create_node("request_executor_client", context=ctx)
    got, running, peak = [], [0], [0]
    lock, fail = threading.Lock(), threading.Event()

    def slow(request, response):
        with lock:
            running[0] += 1
            peak[0] = max(peak[0], running[0])
        _hold_the_gil()
        with lock:
            running[0] -= 1
        if fail.is_set():
            raise RuntimeError("a request's bug")
        response.success = True
        return response

    def take(msg):
        sent = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        got.append(time.time() - sent)                   # s: from publish to the callback
    served.create_subscription(JointState, TOPIC, take, 10)
    served.create_service(Trigger, "/request_executor/slow", slow, callback_group=ReentrantCallbackGroup())
    ex = RequestExecutor(num_threads=4, context=ctx)
    ex.add_node(served)
    errors = []

    def spin():
        try:
            ex.spin()
        except Exception as e:             # what a pooled callback raised
            errors.append(e)
    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    cex = SingleThreadedExecutor(context=ctx)
    cex.add_node(client)
    threading.Thread(target=cex.spin, daemon=True).start()
    pub = client.create_publisher(JointState, TOPIC, 10)
    cli = client.create_client(Trigger, "/request_executor/slow")
    assert cli.wait_for_service(timeout_sec=20)
    assert wait_until(lambda: pub.get_subscription_count() > 0, 20)
    yield dict(fail=fail, got=got, peak=peak, pub=pub, cli=cli, errors=errors, spinner=spinner)
    ex.shutdown()
    cex.shutdown()
    served.destroy_node()
    client.destroy_node()
    rclpy.try_shutdown(context=ctx)


STREAM = """
import sys, time, rclpy
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node("request_executor_stream")
pub = node.create_publisher(JointState, sys.argv[3], 10)
while pub.get_subscription_count() == 0:
    time.sleep(0.01)
sys.stdout.write("matched\\n"); sys.stdout.flush()
sys.stdin.readline()
msg = JointState(name=[f"j{i}" for i in range(6)], position=[0.0] * 6, velocity=[0.0] * 6)
n, end = 0, time.monotonic() + float(sys.argv[1])
while time.monotonic() < end:
    t = time.time()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int((t % 1) * 1e9)
    pub.publish(msg)
    n += 1
    time.sleep(float(sys.argv[2]))
time.sleep(0.5)
print(n, flush=True)
"""


def _stream(topic: str) -> subprocess.Popen:
    """The joint-state stream's process, matched to a subscriber on ``topic``
    and waiting for "go" (``_sent``)."""
    stream = subprocess.Popen([sys.executable, "-c", STREAM, str(REQUEST), str(1.0 / RATE), topic], env=node_env(),
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert stream.stdout.readline().strip() == "matched"
    return stream


def _sent(stream: subprocess.Popen) -> int:
    """Let the stream run for REQUEST s; the states it sent."""
    stream.stdin.write("go\n")
    stream.stdin.flush()
    return int(stream.communicate(timeout=30)[0])


def _plain_spin_takes() -> tuple[int, int]:
    """(taken, sent): the same stream into a SingleThreadedExecutor's
    subscription, its only entity, while two plain threads hold the GIL as
    the requests do: what the GIL leaves any spin thread on this machine at
    this minute (the baseline of the request executor's share)."""
    ctx = Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("request_executor_baseline", context=ctx)
    got = []
    node.create_subscription(JointState, TOPIC + "_baseline", lambda msg: got.append(msg), 10)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    threading.Thread(target=ex.spin, daemon=True).start()
    try:
        stream = _stream(TOPIC + "_baseline")
        holders = [threading.Thread(target=_hold_the_gil) for _ in range(2)]
        for h in holders:
            h.start()
        sent = _sent(stream)
        for h in holders:
            h.join()
        return len(got), sent
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def test_the_stream_is_taken_whole_while_requests_run(pair):
    """A robot's joint states (another process, RATE Hz) while two requests
    run, each a second of Python holding the GIL (a plan): the stream is taken
    as a plain SingleThreadedExecutor's spin thread takes it while two threads
    hold the GIL alike, measured just before in the same test, not starved as
    on rclpy's MultiThreadedExecutor (KEEP_LAST 10: a state topic keeps its
    newest; some drop while a spin thread waits for the GIL). What either
    takes swings with the machine's load from one second to the next: this
    executor took 50-90 % of the stream in ten runs on one morning (63 %
    in a clean clone's run, 91-97 % on quieter days), the plain spin thread
    43-97 % just before it, their ratio 0.55-1.74; the MultiThreadedExecutor
    0.10-0.15 of the plain spin thread's share (a tenth of the stream)."""
    base_taken, base_sent = _plain_spin_takes()
    stream = _stream(TOPIC)
    futures = [pair["cli"].call_async(Trigger.Request()) for _ in range(2)]
    sent = _sent(stream)
    assert wait_until(lambda: all(f.done() for f in futures), 10 * REQUEST)
    assert all(f.result().success for f in futures)
    assert pair["peak"][0] == 2                          # both requests at once, on the pool
    assert min(sent, base_sent) > 0.5 * RATE * REQUEST   # the stream ran at its rate
    share, base_share = len(pair["got"]) / sent, base_taken / base_sent
    assert share >= base_share / 3, (len(pair["got"]), sent, base_taken, base_sent)     # not starved


def test_what_a_request_raised_ends_the_spin_at_its_next_turn(pair):
    pair["fail"].set()
    future = pair["cli"].call_async(Trigger.Request())
    time.sleep(1.5 * REQUEST)
    assert not pair["errors"] and not future.done()      # raised, never answered
    pair["pub"].publish(JointState())                    # the spin's next turn
    assert wait_until(lambda: pair["errors"], 10)
    assert "a request's bug" in str(pair["errors"][0])
