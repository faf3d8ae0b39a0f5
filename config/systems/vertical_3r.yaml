# The thesis's chapter-4 system: two planar 3-joint arms in a vertical plane
# with gravity (0, -g), bases at (-l0, 0) and (+l0', 0), the object held
# rigidly at a distance r beyond each last joint (thesis fig. 4.x, eq. 4.10-4.12).
# The thesis gives no numbers. These are chosen to be realistic for a pair of
# small electric arms (about 1 m reach, 6 kg moving mass each) and are the
# suite's own: links 0.40 / 0.35 / 0.15 m (r = 0.15 m: the tool is at the end
# of the third link), masses 4 / 3 / 1 kg with the centre of mass at mid-link
# and uniform-rod inertias m L^2 / 12; torque limits 60 / 40 / 15 N.m;
# velocity limits 2.5 / 3 / 4 rad/s; acceleration limits 15 / 20 / 30 rad/s^2;
# position ranges +-170 degrees. The bases are 0.8 m apart (l0 = l0' = 0.4 m).
# The object is a 2 kg box 0.30 x 0.10 x 0.10 m held at the middle of its two
# small faces (phi1 = 0, phi2 = pi: each tool's x axis points into the box).
system:
  name: vertical_3r
  description: "Thesis chapter 4: two planar 3-joint arms in a vertical plane, rigid grasps, gravity"
  planar: true
  gravity: [0.0, -9.81, 0.0]
  arms:
    - name: left
      base: {x: -0.4, y: 0.0, yaw: 0.0}
      links:
        - {length: 0.40, com: 0.20, mass: 4.0, izz: 0.05333, radius: 0.04}
        - {length: 0.35, com: 0.175, mass: 3.0, izz: 0.030625, radius: 0.035}
        - {length: 0.15, com: 0.075, mass: 1.0, izz: 0.001875, radius: 0.03}
      joints:
        - {name: left_joint1, lower: -2.967, upper: 2.967, velocity: 2.5, acceleration: 15.0, effort: 60.0}
        - {name: left_joint2, lower: -2.967, upper: 2.967, velocity: 3.0, acceleration: 20.0, effort: 40.0}
        - {name: left_joint3, lower: -2.967, upper: 2.967, velocity: 4.0, acceleration: 30.0, effort: 15.0}
    - name: right
      base: {x: 0.4, y: 0.0, yaw: 0.0}
      links:
        - {length: 0.40, com: 0.20, mass: 4.0, izz: 0.05333, radius: 0.04}
        - {length: 0.35, com: 0.175, mass: 3.0, izz: 0.030625, radius: 0.035}
        - {length: 0.15, com: 0.075, mass: 1.0, izz: 0.001875, radius: 0.03}
      joints:
        - {name: right_joint1, lower: -2.967, upper: 2.967, velocity: 2.5, acceleration: 15.0, effort: 60.0}
        - {name: right_joint2, lower: -2.967, upper: 2.967, velocity: 3.0, acceleration: 20.0, effort: 40.0}
        - {name: right_joint3, lower: -2.967, upper: 2.967, velocity: 4.0, acceleration: 30.0, effort: 15.0}
  object:
    name: box
    mass: 2.0
    shape: {box: [0.30, 0.10, 0.10]}
  grasps:
    - {arm: left, type: rigid, pose: {x: -0.15, y: 0.0, yaw: 0.0}}
    - {arm: right, type: rigid, pose: {x: 0.15, y: 0.0, yaw: 3.14159265358979}}
scenarios:
  - name: demo
    description: "Default scenario: lift the box 0.15 m, move it 0.10 m right and tilt it 17 degrees"
    start: {x: 0.0, y: 0.40, yaw: 0.0}
    goal: {x: 0.10, y: 0.55, yaw: 0.30}
    criterion: min_time
    mode: dynamic
    knots: 8
    knot_spacing: cosine          # within 0.8 % of the collocation optimum (4 uniform knots: 2.4 %)
    branches: {left: -1, right: 1}
  - name: vertical_3r_time_torque
    description: "The same transfer with the time + torque criterion (mu = 0.5)"
    start: {x: 0.0, y: 0.40, yaw: 0.0}
    goal: {x: 0.10, y: 0.55, yaw: 0.30}
    criterion: time_torque
    mu: 0.5
    mode: dynamic
    knots: 8
    knot_spacing: cosine
    branches: {left: -1, right: 1}
