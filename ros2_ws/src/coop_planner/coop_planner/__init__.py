"""coop_planner: optimal transfer planning (library, no rclpy; the node is ``node``).

``spline`` (clamped cubic splines over normalised time with moving knots),
``limits`` (one class per kind of limit: its rows of the search's epigraph,
its ratios at T, its closed-form bound on the transfer time T),
``criteria`` (one class per criterion: its S coefficients and optimal T in closed form),
``timescale`` (the admissible set and best T of one shape),
``problem`` (object-pose coordinates -> both arms' joints and torque split),
``search`` (an SQP on the epigraph, multi-start; ``sqp`` the solver), ``planner`` (requests in,
sampled plans out).
"""
