"""coop_scene: the 3D scene of the arms and the object as visualization_msgs/MarkerArray."""
