# Seed thesis, example 2 (sec. 5.2): two different 2-joint SCARA arms carrying
# the sphere of example 1 (diameter 0.1 m, 1 kg) in a horizontal plane.
#
# Kept verbatim: links, qd_max, Gamma_max, arm 1's start and goal joints.
# Base layout: arm 1 at the origin; arm 2 at (-0.4190, -0.0386) m, derived so
# that both tables' START configurations put the tool points at one point
# (-0.0257, -0.1869) m (the thesis states no layout). Point grasps at the
# sphere's centre (point mass, mobility 2), as in example 1.
# Not self-consistent (method.md sec. 6): the tables move arm 1's tool by
# 0.148 m and arm 2's by 0.226 m, so no layout holds one object at both ends.
# The preset keeps arm 1's goal and derives arm 2 by closure. Table arm 2
# values, for comparison (not used): start (0.3671, -2.36789) -- equal to the
# derived start by construction of the layout -- goal (-0.32964, -2.8717).
# Gravity along the joint axes; no acceleration limits; ranges +-pi assumed.
system:
  name: seed_example2
  description: "Seed example 2: two different 2-joint SCARA arms, sphere held at its centre"
  planar: true
  gravity: [0.0, 0.0, -9.81]
  arms:
    - name: arm1
      base: {x: 0.0, y: 0.0, yaw: 0.0}
      links:
        - {length: 0.25, com: 0.15, mass: 10.0, izz: 0.05}
        - {length: 0.25, com: 0.15, mass: 5.0, izz: 0.1255}
      joints:
        - {name: arm1_joint1, lower: -3.14159, upper: 3.14159, velocity: 3.0, acceleration: null, effort: 40.0}
        - {name: arm1_joint2, lower: -3.14159, upper: 3.14159, velocity: 3.0, acceleration: null, effort: 25.0}
    - name: arm2
      base: {x: -0.41899, y: -0.03864, yaw: 0.0}
      links:
        - {length: 0.60, com: 0.40, mass: 12.0, izz: 0.5}
        - {length: 0.40, com: 0.20, mass: 12.0, izz: 0.8575}
      joints:
        - {name: arm2_joint1, lower: -3.14159, upper: 3.14159, velocity: 5.0, acceleration: null, effort: 45.0}
        - {name: arm2_joint2, lower: -3.14159, upper: 3.14159, velocity: 4.0, acceleration: null, effort: 30.0}
  object:
    name: sphere
    mass: 1.0
    shape: {sphere: 0.1}
  grasps:
    - {arm: arm1, type: point, pose: {x: 0.0, y: 0.0}}
    - {arm: arm2, type: point, pose: {x: 0.0, y: 0.0}}
scenarios:
  - name: seed_example2
    description: "Example 2 as in the thesis: velocity limits only (kinematic mode)"
    start: {arm: arm1, q: [-0.52359, -2.36789]}
    goal: {arm: arm1, q: [-1.04719, -2.87178]}
    criterion: min_time
    mode: kinematic
    knots: 8
    knot_spacing: cosine          # no acceleration limits: the optimum ramps at once (see coop_planner.spline)
    branches: {arm1: -1, arm2: -1}
    reference:
      T_seed: 0.50
      seed_object_displacement_m: 0.025
      table_arm2_start: [0.3671, -2.36789]
      table_arm2_goal: [-0.32964, -2.8717]
