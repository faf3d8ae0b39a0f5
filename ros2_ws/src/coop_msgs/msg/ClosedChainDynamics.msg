# Closed-chain inverse dynamics of one plan: joint torques of every arm and the
# generalised contact forces at the grasps. Published latched on
# /coop/closed_chain_dynamics by coop_dynamics.

uint8 STATUS_OK = 0
uint8 STATUS_REJECTED = 1         # input trajectories malformed/unpaired/inconsistent: see status_message
uint8 STATUS_FAILED = 2           # dynamics could not be computed (singular configuration, ...)

std_msgs/Header header            # stamp: plan start time (the trajectories' stamp); frame_id: world
string plan_id
string scenario
uint8 status
string status_message             # reason when status != STATUS_OK
string distribution_rule          # load-distribution rule: torque_optimal | min_norm | torque_qp
bool feasible                     # every |torque| <= its limit on every sample
float64[] time_from_start         # N sample times, s
ArmDynamics[] arms
geometry_msgs/Wrench[] object_wrench   # N: wrench the object requires about its centre of mass, world frame
float64 max_abs_effort_ratio      # max over arms, joints, samples of |effort| / limit
float64 max_internal_force        # N: largest norm of an internal force
float64 max_closure_position_residual     # m: largest gap between the arms' views of the object
float64 max_closure_orientation_residual  # rad
