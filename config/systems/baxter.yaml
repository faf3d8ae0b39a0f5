# Baxter (Rethink Robotics, URDF from example-robot-data): the robot's two
# 7-joint arms carry a box held rigidly between its grippers. Both arms are
# taken from the one URDF (tips left_gripper / right_gripper; the head and
# the gripper fingers are locked), placed at the world origin.
#
# Redundancy resolution (stated): each arm has 7 joints for the 6 coordinates
# a rigid grasp fixes; the upper-arm roll joint e0 is held at its posture
# value for the whole transfer, so the six other joints follow the object
# exactly (square grasp Jacobians) and the joint path is a function of the
# object's path. The posture is the arms' configuration at the start (found
# by 7-joint IK from Baxter's untucked pose); its e0 is the value held.
# The grippers point down and hold the box's side faces.
#
# Limits: the URDF's ranges, velocities (1.5 rad/s shoulder/elbow, 4 rad/s
# wrist) and efforts (50 / 15 N.m); no acceleration limits in the URDF:
# 4 rad/s^2 here.
system:
  name: baxter
  description: "Baxter's two 7-joint arms (e0 held), a box held between the grippers (spatial)"
  planar: false
  gravity: [0.0, 0.0, -9.81]
  arms:
    - name: left
      urdf: {package: example-robot-data, file: robots/baxter_description/urdf/baxter.urdf}
      tip: left_gripper
      acceleration: 4.0
      posture: [-0.33, -0.61, -0.725, 1.89, -2.14, -0.70, -0.88]
      hold: [left_e0]
    - name: right
      urdf: {package: example-robot-data, file: robots/baxter_description/urdf/baxter.urdf}
      tip: right_gripper
      acceleration: 4.0
      posture: [0.33, -0.61, 0.725, 1.89, 2.14, -0.70, 0.88]
      hold: [right_e0]
  object:
    name: box
    mass: 1.5
    shape: {box: [0.25, 0.4, 0.2]}
  grasps:
    - {arm: left, type: rigid, pose: {y: 0.2, roll: 3.141592653589793}}
    - {arm: right, type: rigid, pose: {y: -0.2, roll: 3.141592653589793}}
  # The table under the box (its top 3 cm below the box's start). Collision geometry: the URDF's (cylinders,
  # boxes). The URDF's shoulder, elbow and forearm housings overlap (or come within millimetres of) the links
  # two joints on by design, at every posture; those pairs are not checked:
  environment:
    - {name: table, box: [0.8, 1.4, 0.05], pose: {x: 0.85, z: -0.255}}
  allowed_contacts:
    - [left/left_lower_elbow, left/left_upper_elbow_visual]
    - [right/right_lower_elbow, right/right_upper_elbow_visual]
    - [left/left_lower_forearm, left/left_upper_forearm_visual]
    - [right/right_lower_forearm, right/right_upper_forearm_visual]
    - [left/left_wrist, left/left_upper_forearm_visual]
    - [right/right_wrist, right/right_upper_forearm_visual]
    - [left/left_upper_shoulder, left/left_upper_elbow]
    - [right/right_upper_shoulder, right/right_upper_elbow]
    - [left/left_upper_forearm, left/left_upper_elbow_visual]
    - [right/right_upper_forearm, right/right_upper_elbow_visual]
scenarios:
  - name: baxter_box_transfer
    description: "Carry the box 0.1 m forward, 0.08 m left and 0.15 m up, turning it 0.3 rad about z"
    start: {x: 0.6, y: 0.0, z: -0.1}
    goal: {x: 0.7, y: 0.08, z: 0.05, yaw: 0.3}
    criterion: time_torque
    mu: 0.5
    mode: dynamic
    knots: 4
