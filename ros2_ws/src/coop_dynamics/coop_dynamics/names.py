"""The suite's names on the wire, one place for nodes, tools, tests and
benchmarks (no rclpy: the report and the recording tools read them too).

Every node runs in the namespace NAMESPACE (its default; the launch file
and the demo start the nodes there, ``--ros-args -r __ns:=/lab1`` moves a
node) and names its topics relative to it (``local``), so ROS remapping
moves any of them (``-r left/joint_trajectory:=/left_arm_controller/
joint_trajectory``). The constants below are the full names, for the tools
outside the nodes (report, replay, benchmarks, tests); ``moved`` gives them
under another namespace. The arms' state and the robot description belong
to the robot and stay at the root (ROS convention; remap them like any
topic, e.g. ``-r /joint_states:=/arms/joint_states``).
"""
NAMESPACE = "/coop"

PLANNER_NODE = "planner"                                    # node names, under NAMESPACE
DYNAMICS_NODE = "dynamics"
SCENE_NODE = "scene"
SIM_NODE = "sim"
RECORDER_NODE = "recorder"

PLAN_SUMMARY = f"{NAMESPACE}/plan_summary"                  # coop_msgs/PlanSummary
OBJECT_PATH = f"{NAMESPACE}/object_path"                    # nav_msgs/Path
BOTH_ARMS_TRAJECTORY = f"{NAMESPACE}/joint_trajectory"      # both arms' joints in one JointTrajectory
DYNAMICS = f"{NAMESPACE}/closed_chain_dynamics"             # coop_msgs/ClosedChainDynamics
SYSTEM_DESCRIPTION = f"{NAMESPACE}/system_description"      # std_msgs/String
SCENE_LIVE = f"{NAMESPACE}/scene/live"                      # visualization_msgs/MarkerArray
SCENE_PLAN = f"{NAMESPACE}/scene/plan"
SIM = f"{NAMESPACE}/sim"                                    # the simulation's outputs
SIM_TRACKING = f"{SIM}/tracking"                            # coop_msgs/TrackingSummary
SIM_OBJECT_POSE = f"{SIM}/object_pose"                      # geometry_msgs/PoseStamped
OBJECT_WRENCH = f"{NAMESPACE}/object/wrench"                # geometry_msgs/WrenchStamped stream
JOINT_STATES = "/joint_states"                              # the arms' state (the robot's: at the root)
ROBOT_DESCRIPTION = "/robot_description"

PLAN_SERVICE = f"{NAMESPACE}/{PLANNER_NODE}/plan_transfer"  # service and action (the node's own)
SIM_RESET = f"{NAMESPACE}/{SIM_NODE}/reset"                 # std_srvs/Trigger

TRAJECTORY = NAMESPACE + "/{arm}/joint_trajectory"          # per arm: trajectory_msgs/JointTrajectory


def trajectory(arm: str) -> str:
    """The arm's planned trajectory topic."""
    return TRAJECTORY.format(arm=arm)


def arm_stream(arm: str, kind: str) -> str:
    """A per-sample stream of an arm: kind 'joint_states' or 'grasp_wrench'."""
    return f"{NAMESPACE}/{arm}/{kind}"


def sim_grasp_wrench(arm: str) -> str:
    return f"{SIM}/{arm}/grasp_wrench"


def local(name: str) -> str:
    """A full name as a node in NAMESPACE uses it: relative to its namespace
    (names at the root stay absolute)."""
    prefix = NAMESPACE + "/"
    return name[len(prefix):] if name.startswith(prefix) else name


def moved(name: str, namespace: str) -> str:
    """A full name as it is when the nodes run in ``namespace`` instead."""
    local_name = local(name)
    return name if local_name.startswith("/") else f"{namespace.rstrip('/')}/{local_name}"
