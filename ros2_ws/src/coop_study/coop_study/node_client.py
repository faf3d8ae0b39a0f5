"""The study's variants sent to a running planning node (``--node``): each
variant becomes one ``PlanTransfer`` service call to
``/coop/planner/plan_transfer`` (start and goal poses, criterion, mode,
weights, budget, seed), one at a time, so a study runs on a live system
with that node's configuration and defaults. Variants that change the
system (``object.*``, ``arms.*``) cannot go to a node, whose system is its
own: the study is refused. The peak torque ratio and internal force are
computed here from the returned trajectories (the same closed-chain
dynamics the dynamics node runs)."""
from __future__ import annotations

import time

import numpy as np

from coop_dynamics import names
from coop_dynamics.model import build_chain
from coop_dynamics.system import ConfigError

from .rows import clearance_summary, dynamics_summary, empty_row
from .variant import applied

SERVICE = names.PLAN_SERVICE


def _pose_msg(t):
    from geometry_msgs.msg import Point, Pose, Quaternion
    (x, y, z), (qx, qy, qz, qw) = t
    return Pose(position=Point(x=x, y=y, z=z), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


def node_backend(config, base: dict, keys, variants, timeout: float = 120.0):
    """Yields (row, timing) per variant, planned by the node."""
    bad = [k for k in keys if k.startswith(("object.", "arms."))]
    if bad:
        raise ConfigError(f"--node: {', '.join(bad)} change the system, which a running planning node does "
                          "not take from a request; run this study without --node")
    import rclpy
    from coop_msgs.msg import PlanError
    from coop_msgs.srv import PlanTransfer
    from coop_planner.messages import BINDINGS, CRITERION_CODES, MODE_CODES
    names = {v: k for k, v in vars(PlanError).items() if k.isupper() and isinstance(v, int)}
    bindings = {v: k for k, v in BINDINGS.items()}
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("coop_study_client", context=ctx)
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    try:
        client = node.create_client(PlanTransfer, SERVICE)
        if not client.wait_for_service(timeout_sec=20.0):
            raise ConfigError(f"--node: the planning service {SERVICE} is not available (is the suite up?)")
        chain = build_chain(config.system_of(base["scenario"]))
        for v in variants:
            _, req = applied(config, base, v.values)
            msg = PlanTransfer.Request(scenario=req.scenario, seed=req.seed,
                                       criterion=CRITERION_CODES.get(req.criterion or "", 0), mode=MODE_CODES.get(req.mode or "", 0),
                                       mu=req.mu or 0.0, alpha=-1.0 if req.alpha is None else req.alpha,
                                       max_iterations=req.max_iterations or 0, max_seconds=req.max_seconds or 0.0)
            if req.start is not None:
                msg.use_custom_poses, msg.start, msg.goal = True, _pose_msg(req.start), _pose_msg(req.goal)
            t0 = time.perf_counter()
            fut = client.call_async(msg)
            executor.spin_until_future_complete(fut, timeout_sec=timeout)
            res = fut.result()
            row = empty_row(v, keys)
            if res is None:
                row.update(error="TIMEOUT", message=f"no answer from {SERVICE} within {timeout:.0f} s")
            elif not res.success:
                row.update(error=names.get(res.error_code, str(res.error_code)), message=res.message)
            else:
                arrays = [np.array([[getattr(p, f) for p in tr.points] for f in ("positions", "velocities",
                                    "accelerations")]) for tr in res.trajectories]
                row.update(success=True, T=res.transfer_time, criterion_value=res.criterion_value,
                           binding=bindings.get(res.bounds.binding, ""), partial=res.partial,
                           iterations=res.stats.iterations, evaluations=res.stats.evaluations, message=res.message,
                           **clearance_summary(res.clearance_min, res.closest_pair),
                           **dynamics_summary(chain, *[[a[i] for a in arrays] for i in range(3)], "torque_qp"))
            yield row, {"id": v.id, "plan_time_s": time.perf_counter() - t0, "worker": SERVICE}
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
