"""coop_record: the suite's recordings (no rclpy outside the nodes).

``definitions`` (full ros2msg definitions from the installed interface
files), ``bag`` (rosbag2-layout MCAP writer), ``recorder`` (the node),
``replay`` (republishes a recording), ``reading`` (decodes a recording with
the definitions stored in it), ``report`` (plots and a summary).
"""
