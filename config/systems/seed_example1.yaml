# Seed thesis, example 1 (sec. 5.2): two identical 2-joint "IBM SCARA" arms
# carrying a sphere (diameter 0.1 m, 1 kg) in a horizontal plane.
#
# Kept verbatim from the tables: links (L, Xg, M, Izz), qd_max (arm 1's "-3"
# read as 3), Gamma_max, and arm 1's start and goal joints.
# Base layout: arm 1 at the origin; arm 2 at (0, 0.5) m, where both tables'
# START configurations put the two tool points at one point (0.4330, 0.2500) m
# (to 2e-5 m): the thesis's own layout. Both arms hold the sphere at its centre
# by point grasps: the sphere's spin is free and unactuated, so the object is a
# point mass with 2 controlled coordinates (x, y) and the chain has mobility 2.
# The tables are not self-consistent at the goal (method.md sec. 6): arm 1's
# goal puts the sphere at (0.6160, 0.6886) m, arm 2's would put it at
# (0.8651, 0.4260) m. The preset keeps arm 1's goal and derives arm 2 by
# closure (elbow branch of the table's start). Table arm 2 values, for
# comparison (not used): start (0.5236, -2.0944) -- equal to the derived start --
# goal (0.4337, -1.0381); derived goal: see `reference.derived_arm2_goal`.
# Gravity is along the joint axes (horizontal plane): no gravity torque.
# No acceleration limits are given (null). Position ranges are not given:
# +-pi is assumed.
system:
  name: seed_example1
  description: "Seed example 1: two 2-joint SCARA arms, sphere held at its centre (horizontal plane)"
  planar: true
  gravity: [0.0, 0.0, -9.81]
  arms:
    - name: arm1
      base: {x: 0.0, y: 0.0, yaw: 0.0}
      links:
        - {length: 0.50, com: 0.25, mass: 5.0, izz: 0.8575, radius: 0.03}
        - {length: 0.50, com: 0.25, mass: 5.0, izz: 0.8575, radius: 0.03}
      joints:
        - {name: arm1_joint1, lower: -3.14159, upper: 3.14159, velocity: 3.0, acceleration: null, effort: 45.0}
        - {name: arm1_joint2, lower: -3.14159, upper: 3.14159, velocity: 3.0, acceleration: null, effort: 30.0}
    - name: arm2
      base: {x: 0.0, y: 0.5, yaw: 0.0}
      links:
        - {length: 0.50, com: 0.25, mass: 5.0, izz: 0.8575, radius: 0.03}
        - {length: 0.50, com: 0.25, mass: 5.0, izz: 0.8575, radius: 0.03}
      joints:
        - {name: arm2_joint1, lower: -3.14159, upper: 3.14159, velocity: 3.0, acceleration: null, effort: 45.0}
        - {name: arm2_joint2, lower: -3.14159, upper: 3.14159, velocity: 4.0, acceleration: null, effort: 30.0}
  object:
    name: sphere
    mass: 1.0
    shape: {sphere: 0.1}
  grasps:
    - {arm: arm1, type: point, pose: {x: 0.0, y: 0.0}}
    - {arm: arm2, type: point, pose: {x: 0.0, y: 0.0}}
  allowed_contacts:
    - [arm1/link2, arm2/link2]          # both forearms end at the sphere's centre
scenarios:
  - name: seed_example1
    description: "Example 1 as in the thesis: velocity limits only (kinematic mode)"
    start: {arm: arm1, q: [-0.5235, 2.0943]}
    goal: {arm: arm1, q: [0.4484, 0.7853]}
    criterion: min_time
    mode: kinematic
    knots: 8
    knot_spacing: cosine          # no acceleration limits: the optimum ramps at once (see coop_planner.spline)
    branches: {arm1: 1, arm2: -1}
    reference:
      T_seed: 0.59
      seed_object_displacement_m: 0.04
      table_arm2_start: [0.5236, -2.0944]
      table_arm2_goal: [0.4337, -1.0381]
  - name: seed_example1_dynamic
    description: "Example 1 with its torque limits enforced on the closed chain"
    start: {arm: arm1, q: [-0.5235, 2.0943]}
    goal: {arm: arm1, q: [0.4484, 0.7853]}
    criterion: min_time
    mode: dynamic
    knots: 12                     # its family's optimum with 8 knots is 1.24 % above the converged collocation, with 12: 0.91 %
    knot_spacing: cosine          # no acceleration limits: the optimum ramps at once (see coop_planner.spline)
    branches: {arm1: 1, arm2: -1}
  - name: seed_example1_around_post
    description: "Carry the sphere 0.62 m past a post (a vertical cylinder, radius 3 cm) that stands on its straight path: the plan goes around it"
    start: {x: 0.67, y: -0.09}
    goal: {x: 0.71, y: 0.53}
    criterion: min_time
    mode: dynamic
    knots: 6
    branches: {arm1: 1, arm2: -1}
    environment:
      - {name: post, cylinder: {radius: 0.03, length: 0.3}, pose: {x: 0.735, y: 0.22}}
