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
scenarios:
  - name: ur5_box_lift_turn
    description: "Lift the box 0.2 m, slide it 0.15 m sideways and turn it 0.4 rad about z and 0.25 rad about x"
    start: {x: 0.0, y: -0.05, z: 0.35}
    goal: {x: 0.0, y: 0.10, z: 0.55, roll: 0.25, yaw: 0.4}
    criterion: time_torque
    mu: 0.5
    mode: dynamic
    knots: 4
