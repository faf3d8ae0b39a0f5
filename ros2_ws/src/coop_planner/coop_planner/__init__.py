"""coop_planner: optimal transfer planning (library, no rclpy; the node is ``node``).

``spline`` (clamped cubic splines over normalised time with moving knots),
``constraints`` (bounds on the transfer time T from each kind of limit),
``criteria`` (the criteria and their optimal T in closed form),
``timescale`` (the admissible set and best T of one shape),
``problem`` (object-pose coordinates -> both arms' joints and torque split),
``search`` (SLSQP on the epigraph, multi-start), ``planner`` (requests in,
sampled plans out).
"""
