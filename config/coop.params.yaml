# ROS parameters of the coop nodes (ros2 launch coop_bringup coop.launch.py
# loads this file; every parameter is declared with a description: see
# `ros2 param describe /coop_planner <name>`). Values here are the defaults.
coop_planner:
  ros__parameters:
    default_scenario: demo
    default_max_iterations: 200      # SLSQP iterations over all starts
    default_max_seconds: 10.0        # s, wall-time budget of one request
    sample_period: 0.01              # s, largest spacing of the published points (more where the motion needs)
    clearance: 0.01                  # m between every checked pair of collision bodies (scenario or request may say)
    search_grid: 4                   # grid intervals per knot segment (final grid: 10x)
    search_starts: 2                 # multi-start count (shapes polished by SLSQP)
    plan_internal_forces: true       # dynamic mode: plan the squeeze too (limits hold under torque_qp)
    frame_id: world
    topic_namespace: /coop
    service_introspection: true
    start_delay: 0.3                 # s from publishing to header.stamp (both arms start then)
    effort_feed_forward: false       # points carry the closed-chain torques (requests may ask: effort)
    joint_states_topic: /joint_states  # the arms' measured state, for start_from_current
    max_state_age: 0.5               # s
    start_velocity_tolerance: 0.01   # rad/s taken as rest
    start_closure_tolerance: 1.0e-3  # m / rad between the arms' views of the object
coop_dynamics:
  ros__parameters:
    scenario: demo
    distribution_rule: torque_qp        # torque_qp | torque_optimal | min_norm
    pairing_timeout: 5.0
    summary_wait: 3.0
    max_pending: 16
    closure_tolerance: 1.0e-6
    publish_streams: true
    stream_timeout: 30.0             # s a stream waits for a subscriber that takes nothing, then drops (warned)
coop_recorder:
  ros__parameters:
    output_dir: runs
    include: [".*"]
    exclude: [""]
    discovery_period: 0.5
    flush_period: 1.0
    burst: 200                       # messages of one topic written per executor round while catching up
