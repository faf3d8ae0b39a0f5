"""coop_sim: a MuJoCo simulation of the two arms and the object, driven like
two joint_trajectory_controllers (library modules import no rclpy)."""
