"""Start the coop suite: planning node, dynamics node and (optionally) the recorder.

    ros2 launch coop_bringup coop.launch.py [config_dir:=...] [scenario:=demo] [record:=true] [output_dir:=runs]
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    config_dir = LaunchConfiguration("config_dir")
    scenario = LaunchConfiguration("scenario")
    params = PathJoinSubstitution([FindPackageShare("coop_bringup"), "config", "coop.params.yaml"])
    return LaunchDescription([
        DeclareLaunchArgument("config_dir", default_value="", description="configuration directory ('' = $COOP_CONFIG_DIR)"),
        DeclareLaunchArgument("scenario", default_value="demo", description="default scenario"),
        DeclareLaunchArgument("record", default_value="true", description="record everything to MCAP"),
        DeclareLaunchArgument("output_dir", default_value="runs", description="where recordings go"),
        Node(package="coop_planner", executable="planner_node", name="coop_planner", output="screen",
             parameters=[params, {"config_dir": config_dir, "default_scenario": scenario}]),
        Node(package="coop_dynamics", executable="dynamics_node", name="coop_dynamics", output="screen",
             parameters=[params, {"config_dir": config_dir, "scenario": scenario}]),
        Node(package="coop_record", executable="recorder", name="coop_recorder", output="screen",
             parameters=[params, {"output_dir": LaunchConfiguration("output_dir")}],
             condition=IfCondition(LaunchConfiguration("record"))),
    ])
