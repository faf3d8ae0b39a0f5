# What a heavier box costs: the demo's transfer with the box's mass from
# 1 to 26 kg (its inertia scaled with it: the same box, denser): velocity-bound at
# first, then the torque limits set T, then the arms cannot hold it.
study:
  name: demo_object_mass
  description: "Minimum transfer time of the demo's transfer against the box's mass"
  scenario: demo
  criterion: min_time
  max_iterations: 60
  vary:
    object.mass: {values: [1.0, 5.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0, 22.0, 24.0, 26.0]}
