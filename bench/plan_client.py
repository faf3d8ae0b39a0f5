"""A client of the planning node's service for the benchmarks: its own
rclpy context, its node spun on a daemon thread."""
from __future__ import annotations

import threading
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from coop_dynamics import names
from coop_msgs.srv import PlanTransfer


class PlanClient:
    def __init__(self, name: str):
        self.ctx = Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        threading.Thread(target=self.executor.spin, daemon=True).start()
        self.client = self.node.create_client(PlanTransfer, names.PLAN_SERVICE)

    def wait(self, timeout: float) -> bool:
        """Whether the service is there within ``timeout`` s."""
        return self.client.wait_for_service(timeout_sec=timeout)

    def call(self, request: PlanTransfer.Request) -> tuple[float, PlanTransfer.Response]:
        """(round trip s, response) of one request."""
        t = time.perf_counter()
        future = self.client.call_async(request)
        while not future.done():
            time.sleep(0.001)
        return time.perf_counter() - t, future.result()

    def close(self) -> None:
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.ctx)
