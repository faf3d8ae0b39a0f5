# Where can the demo's two arms put the box, and how fast? The demo's
# transfer (vertical_3r: two planar 3-joint arms, a 2 kg box, gravity) with
# its start as given and the goal's position over a grid in the arms' plane
# (the goal's orientation as in the scenario). Each cell: the minimum time,
# or why the goal cannot be reached (out of reach, a joint range, the torque
# limits holding the box there).
study:
  name: demo_goal_region
  description: "Minimum transfer time of demo's box over a grid of goal positions"
  scenario: demo
  criterion: min_time
  max_iterations: 60
  vary:
    goal.x: {range: [-0.45, 0.45], steps: 10}
    goal.y: {range: [0.0, 0.7], steps: 8}
