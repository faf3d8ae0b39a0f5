"""The suite's names on the wire, one place for nodes, tools, tests and
benchmarks (no rclpy: the report and the recording tools read them too).

Every topic lives under NAMESPACE; each node also takes its topics as
parameters whose defaults come from here, so a deployment remaps them there
(the launch file) and the tools follow these defaults.
"""
NAMESPACE = "/coop"

PLAN_SUMMARY = f"{NAMESPACE}/plan_summary"                  # coop_msgs/PlanSummary
OBJECT_PATH = f"{NAMESPACE}/object_path"                    # nav_msgs/Path
DYNAMICS = f"{NAMESPACE}/closed_chain_dynamics"             # coop_msgs/ClosedChainDynamics
SYSTEM_DESCRIPTION = f"{NAMESPACE}/system_description"      # std_msgs/String
SCENE_LIVE = f"{NAMESPACE}/scene/live"                      # visualization_msgs/MarkerArray
SCENE_PLAN = f"{NAMESPACE}/scene/plan"
SIM = f"{NAMESPACE}/sim"                                    # the simulation's outputs
SIM_TRACKING = f"{SIM}/tracking"                            # coop_msgs/TrackingSummary
SIM_OBJECT_POSE = f"{SIM}/object_pose"                      # geometry_msgs/PoseStamped
OBJECT_WRENCH = f"{NAMESPACE}/object/wrench"                # geometry_msgs/WrenchStamped stream
JOINT_STATES = "/joint_states"                              # the arms' state (ROS convention)
ROBOT_DESCRIPTION = "/robot_description"

PLANNER_NODE = "coop_planner"
PLAN_SERVICE = f"/{PLANNER_NODE}/plan_transfer"             # service and action
SIM_NODE = "coop_sim"

TRAJECTORY = NAMESPACE + "/{arm}/joint_trajectory"          # per arm: trajectory_msgs/JointTrajectory


def trajectory(arm: str) -> str:
    """The arm's planned trajectory topic."""
    return TRAJECTORY.format(arm=arm)


def arm_stream(arm: str, kind: str, namespace: str = NAMESPACE) -> str:
    """A per-sample stream of an arm: kind 'joint_states' or 'grasp_wrench'."""
    return f"{namespace}/{arm}/{kind}"


def sim_grasp_wrench(arm: str) -> str:
    return f"{SIM}/{arm}/grasp_wrench"
