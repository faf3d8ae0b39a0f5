"""coop_dynamics: closed-chain kinematics and dynamics of two arms holding one
rigid object. The library modules import no rclpy; ``node`` is the ROS adapter.

Modules: ``system`` (configuration), ``model`` (pinocchio models, chain),
``kinematics``, ``closure`` (IK, residuals), ``load_distribution``,
``closed_chain`` (whole-trajectory inverse dynamics, H/T^2 + G split).
"""
