# Seed thesis, example 3 (sec. 5.2): a 2-joint arm (point grasp) and a 3-joint
# arm (rigid grasp) carrying a box 10 x 20 x 10 cm, 1 kg, in a horizontal plane.
#
# Kept verbatim: links, qd_max, Gamma_max, arm 1's start and goal joints, and
# the stated 90 degree turn of the object.
# Base layout: arm 1 at the origin; arm 2 at (0, 0.9) m, where both tables'
# START configurations put the two tool points at one point (0.4672, 0.8770) m
# (to 6e-5 m): the thesis's own layout. Both arms hold the box at that point,
# the middle of its 20 x 10 cm face at x = -0.05 m in the box frame; arm 2
# rigidly (its tool at -2.3561 rad to the box, the table's start), arm 1 by a
# point grasp (a 2-joint arm cannot fix an orientation). Mobility 3.
# The box's yaw is 0 at the start and +pi/2 at the goal ("turned 90 degrees").
# Not self-consistent (method.md sec. 6): the tables move arm 1's tool by
# 0.704 m and arm 2's by 1.281 m. The preset keeps arm 1's goal and the turn,
# and derives arm 2 by closure. Table arm 2 values, for comparison (not used):
# start (1.04719, -1.0471, -2.3561) -- equal to the derived start -- goal
# (2.9679, -1.0471, -0.7853).
# Gravity along the joint axes; no acceleration limits; ranges +-pi assumed.
system:
  name: seed_example3
  description: "Seed example 3: 2-joint arm (point grasp) and 3-joint arm (rigid grasp) turning a box"
  planar: true
  gravity: [0.0, 0.0, -9.81]
  arms:
    - name: arm1
      base: {x: 0.0, y: 0.0, yaw: 0.0}
      links:
        - {length: 0.50, com: 0.25, mass: 8.0, izz: 0.005}
        - {length: 0.60, com: 0.30, mass: 3.0, izz: 0.15}
      joints:
        - {name: arm1_joint1, lower: -3.14159, upper: 3.14159, velocity: 4.0, acceleration: null, effort: 30.0}
        - {name: arm1_joint2, lower: -3.14159, upper: 3.14159, velocity: 6.0, acceleration: null, effort: 25.0}
    - name: arm2
      base: {x: 0.0, y: 0.9, yaw: 0.0}
      links:
        - {length: 0.30, com: 0.15, mass: 5.0, izz: 0.8575}
        - {length: 0.60, com: 0.30, mass: 10.0, izz: 0.12}
        - {length: 0.40, com: 0.20, mass: 5.0, izz: 0.015}
      joints:
        - {name: arm2_joint1, lower: -3.14159, upper: 3.14159, velocity: 3.0, acceleration: null, effort: 30.0}
        - {name: arm2_joint2, lower: -3.14159, upper: 3.14159, velocity: 3.0, acceleration: null, effort: 45.0}
        - {name: arm2_joint3, lower: -3.14159, upper: 3.14159, velocity: 3.0, acceleration: null, effort: 20.0}
  object:
    name: box
    mass: 1.0
    shape: {box: [0.10, 0.20, 0.10]}
  grasps:
    - {arm: arm1, type: point, pose: {x: -0.05, y: 0.0}}
    - {arm: arm2, type: rigid, pose: {x: -0.05, y: 0.0, yaw: -2.3561}}
scenarios:
  - name: seed_example3
    description: "Example 3 as in the thesis: velocity limits only (kinematic mode)"
    start: {arm: arm1, q: [0.5926, 0.89074], yaw: 0.0}
    goal: {arm: arm1, q: [-0.94746, 2.51059], yaw: 1.5708}
    criterion: min_time
    mode: kinematic
    knots: 12                     # with the torque limits its family's optimum with 12 knots is 0.88 % above the converged collocation
    knot_spacing: cosine          # no acceleration limits: the optimum ramps at once (see coop_planner.spline)
    branches: {arm1: 1, arm2: -1}
    reference:
      T_seed: 0.90
      seed_object_displacement_m: 0.09
      seed_object_turn_rad: 1.5708
      table_arm2_start: [1.04719, -1.0471, -2.3561]
      table_arm2_goal: [2.9679, -1.0471, -0.7853]
