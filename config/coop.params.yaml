# ROS parameters of the coop nodes (ros2 launch coop_bringup coop.launch.py
# and make demo load this file). The nodes run in the namespace /coop, so
# the keys match any namespace (/**/<node>). Values here are the defaults
# (each node's parameters dataclass; a test holds the two equal); every
# parameter is declared with a description and range: see
# `ros2 param describe /coop/planner <name>`. config_dir is given per run.
# Topic names are not parameters: remap them (the launch file does, e.g.
# left_trajectory:=...), or move a node with -r __ns:=/other.
/**/planner:
  ros__parameters:
    frame_id: world
    service_introspection: true
    start_delay: 0.3                 # s from publishing to header.stamp (both arms start then)
    max_state_age: 0.5               # s: oldest joint state start_from_current accepts
    start_velocity_tolerance: 0.01   # rad/s taken as rest
    start_closure_tolerance: 1.0e-3  # m / rad between the arms' views of the object
    delivery_timeout: 5.0            # s a plan waits for a subscriber that has not acknowledged the last, then goes (warned)
    default_scenario: demo
    default_max_iterations: 200      # SQP iterations over all starts
    default_max_seconds: 10.0        # s, wall-time budget of one request
    sample_period: 0.01              # s, largest spacing of the published points (more where the motion needs)
    search_grid: 4                   # grid intervals per knot segment (final grid: 10x)
    search_starts: 2                 # multi-start count (shapes polished by the SQP)
    plan_internal_forces: true       # dynamic mode: plan the squeeze too (limits hold under torque_qp)
    effort_feed_forward: false       # points carry the closed-chain torques (requests may ask: effort)
    clearance: 0.01                  # m between every checked pair of collision bodies (scenario or request may say)
/**/dynamics:
  ros__parameters:
    scenario: demo
    distribution_rule: torque_qp     # torque_qp | torque_optimal | min_norm
    pairing_timeout: 5.0             # s
    summary_wait: 3.0                # s
    max_pending: 16
    closure_tolerance: 1.0e-6        # m / rad
    publish_streams: true
    stream_timeout: 30.0             # s a stream (a plan's dynamics) waits for a subscriber that takes (acknowledges) nothing, then drops (goes; warned)
/**/scene:
  ros__parameters:
    rate: 15.0                       # Hz while something moves
    scenario: demo                   # whose workcell /robot_description describes
/**/sim:
  ros__parameters:
    scenario: demo                   # settable at run time (rebuilds the workcell at its start)
    rate: 250.0                      # Hz of /joint_states and the other outputs
    real_time_factor: 1.0            # 0: as fast as possible (then publish_clock)
    publish_clock: false
    timestep: 0.001                  # s
    pd_frequency: 10.0               # Hz, settable at run time
    pd_damping: 1.0
    kp: [0.0]                        # [0.0]: from pd_frequency
    kd: [0.0]
    feed_forward: points             # points | a rule name; settable at run time
    distribution_rule: torque_qp
    start_tolerance: 0.05            # rad
    max_start_delay: 60.0            # s
    pair_wait: 0.5                   # s (simulated)
/**/recorder:
  ros__parameters:
    output_dir: runs
    bag_name: ""
    include: [".*"]
    exclude: [""]
    discovery_period: 0.5
    flush_period: 1.0
    take_period: 0.02                # s: the queued messages are taken and written this often
    burst: 2000                      # messages of one topic written per take at most (the rest at the next)
