"""coop_planner: optimal transfer planning (library, no rclpy).

Modules so far: ``spline`` (clamped cubic splines over normalised time with
moving knots), ``constraints`` (the admissible interval of the transfer time T
of one shape), ``criteria`` (the criteria and their optimal T in closed form).
"""
