# What a heavier box costs: the demo's transfer with the box's mass from
# 0.5 to 12 kg (its inertia scaled with it: the same box, denser).
study:
  name: demo_object_mass
  description: "Minimum transfer time of the demo's transfer against the box's mass"
  scenario: demo
  criterion: min_time
  max_iterations: 60
  vary:
    object.mass: {values: [0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0, 12.0]}
