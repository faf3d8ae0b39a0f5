"""Start the coop suite: planning node, dynamics node, scene node (3D markers),
(optionally) the recorder and (optionally) the MuJoCo simulation of the arms
(sim:=true).

    ros2 launch coop_bringup coop.launch.py [config_dir:=...] [scenario:=demo] [record:=true] [output_dir:=runs]
        [sim:=false] [left_trajectory:=/left_arm_controller/joint_trajectory] [right_trajectory:=...]

Every node runs in the namespace ``namespace`` (default coop: topics
/coop/..., the service /coop/planner/plan_transfer) and names its topics
relative to it. left_trajectory / right_trajectory remap the per-arm
trajectories of the arms named left and right (the demo, UR5 and Baxter
presets) onto the topics two joint_trajectory_controllers listen on (the
dynamics, scene and simulation nodes read them there too); joint_states
remaps the arms' measured state (/joint_states). With sim:=true the
simulation stands in for the arms: it follows those trajectories and
publishes the joint states, from which start_from_current plans.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from coop_dynamics import names


def generate_launch_description():
    config_dir = LaunchConfiguration("config_dir")
    scenario = LaunchConfiguration("scenario")
    params = PathJoinSubstitution([FindPackageShare("coop_bringup"), "config", "coop.params.yaml"])
    namespace = LaunchConfiguration("namespace")
    remap = [(names.local(names.trajectory("left")), LaunchConfiguration("left_trajectory")),
             (names.local(names.trajectory("right")), LaunchConfiguration("right_trajectory")),
             (names.JOINT_STATES, LaunchConfiguration("joint_states"))]
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value=names.NAMESPACE.strip("/"),
                              description="namespace of every node and its topics"),
        DeclareLaunchArgument("config_dir", default_value="", description="configuration directory ('' = $COOP_CONFIG_DIR)"),
        DeclareLaunchArgument("scenario", default_value="demo", description="default scenario"),
        DeclareLaunchArgument("record", default_value="true", description="record everything to MCAP"),
        DeclareLaunchArgument("output_dir", default_value="runs", description="where recordings go"),
        DeclareLaunchArgument("sim", default_value="false",
                              description="simulate the arms and the object in MuJoCo (coop_sim)"),
        DeclareLaunchArgument("left_trajectory", default_value=names.local(names.trajectory("left")),
                              description="topic of the left arm's trajectory (a controller's joint_trajectory; "
                                          "relative: under the namespace)"),
        DeclareLaunchArgument("right_trajectory", default_value=names.local(names.trajectory("right")),
                              description="topic of the right arm's trajectory"),
        DeclareLaunchArgument("joint_states", default_value=names.JOINT_STATES,
                              description="the arms' measured joint states"),
        Node(package="coop_planner", executable="planner_node", name=names.PLANNER_NODE, namespace=namespace,
             output="screen",
             parameters=[params, {"config_dir": config_dir, "default_scenario": scenario}],
             remappings=remap),
        Node(package="coop_dynamics", executable="dynamics_node", name=names.DYNAMICS_NODE, namespace=namespace,
             output="screen",
             parameters=[params, {"config_dir": config_dir, "scenario": scenario}], remappings=remap),
        Node(package="coop_scene", executable="scene_node", name=names.SCENE_NODE, namespace=namespace,
             output="screen",
             parameters=[params, {"config_dir": config_dir}], remappings=remap),
        Node(package="coop_sim", executable="sim_node", name=names.SIM_NODE, namespace=namespace,
             output="screen",
             parameters=[params, {"config_dir": config_dir, "scenario": scenario}], remappings=remap,
             condition=IfCondition(LaunchConfiguration("sim"))),
        Node(package="coop_record", executable="recorder", name=names.RECORDER_NODE, namespace=namespace,
             output="screen",
             parameters=[params, {"output_dir": LaunchConfiguration("output_dir")}],
             condition=IfCondition(LaunchConfiguration("record"))),
    ])
