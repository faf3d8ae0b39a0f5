# Two UR5 arms (Universal Robots, URDF from example-robot-data) facing each
# other across a table, carrying an 8 kg box (within the two arms' 5 kg payloads) with rigid grasps on its two end
# faces. Spatial: the object's pose has 6 coordinates, each arm 6 joints, so
# both grasp Jacobians are square and the chain has mobility 6.
#
# Limits: the URDF's position ranges (+-2 pi, elbow +-pi), velocities
# (3.15 / 3.2 rad/s) and efforts (150 N.m shoulder/elbow, 28 N.m wrist);
# URDF has no acceleration limits: 8 rad/s^2 here (a conservative figure
# for a loaded UR5), and the wrist efforts are derated to 12 N.m so that the
# torque limits, not only the rates, shape the dynamic plans.
system:
  name: two_ur5
  description: "Two UR5 arms facing each other, a box held rigidly at its end faces (spatial)"
  planar: false
  gravity: [0.0, 0.0, -9.81]
  arms:
    - name: left
      urdf: {package: example-robot-data, file: robots/ur_description/urdf/ur5_robot.urdf}
      tip: tool0
      prefix: left_
      base: {x: -0.6, y: 0.0, z: 0.0}
      acceleration: 8.0
      limits:
        wrist_1_joint: {effort: 12.0}
        wrist_2_joint: {effort: 12.0}
        wrist_3_joint: {effort: 12.0}
      posture: [-0.5, -1.77, 1.93, -0.16, 1.07, -1.57]
    - name: right
      urdf: {package: example-robot-data, file: robots/ur_description/urdf/ur5_robot.urdf}
      tip: tool0
      prefix: right_
      base: {x: 0.6, y: 0.0, z: 0.0, yaw: 3.141592653589793}
      acceleration: 8.0
      limits:
        wrist_1_joint: {effort: 12.0}
        wrist_2_joint: {effort: 12.0}
        wrist_3_joint: {effort: 12.0}
      posture: [-0.19, -1.77, 1.93, -0.16, 1.38, 1.57]
  object:
    name: box
    mass: 8.0
    shape: {box: [0.4, 0.25, 0.2]}
  grasps:
    # tool z axis (out of the flange) pointing into the box's end faces
    - {arm: left, type: rigid, pose: {x: -0.2, pitch: 1.5707963267948966}}
    - {arm: right, type: rigid, pose: {x: 0.2, pitch: -1.5707963267948966}}
  # The table the arms stand on (its top at z = 0, the bases' plane). Collision geometry: the URDF's meshes
  # (convex hulls). Pairs of one arm's links two apart that the hulls bring within a few millimetres at
  # the postures (the wrists are built that way: their joints keep them from touching), as MoveIt's UR
  # configuration also leaves them unchecked:
  environment:
    - {name: table, box: [2.0, 1.2, 0.05], pose: {z: -0.03}}
  allowed_contacts:
    - [left/wrist_1_link, left/wrist_3_link]
    - [right/wrist_1_link, right/wrist_3_link]
    - [left/forearm_link, left/wrist_2_link]
    - [right/forearm_link, right/wrist_2_link]
scenarios:
  - name: ur5_box_lift_turn
    description: "Lift the box 0.2 m, slide it 0.15 m sideways and turn it 0.4 rad about z and 0.25 rad about x"
    start: {x: 0.0, y: -0.05, z: 0.35}
    goal: {x: 0.0, y: 0.10, z: 0.55, roll: 0.25, yaw: 0.4}
    criterion: time_torque
    mu: 0.5
    mode: dynamic
    knots: 4
  - name: ur5_over_barrier
    description: "Carry the box 0.4 m across the table over a 0.35 m barrier that the straight path drives it into"
    start: {x: 0.0, y: -0.2, z: 0.35}
    goal: {x: 0.0, y: 0.2, z: 0.35}
    criterion: min_time
    mode: dynamic
    knots: 4
    clearance: 0.005              # the forearms pass within 1 cm of the box's ends at these poses
    environment:
      - {name: barrier, box: [0.2, 0.04, 0.35], pose: {z: 0.175}}
