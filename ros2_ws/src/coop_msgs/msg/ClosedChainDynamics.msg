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
geometry_msgs/Wrench[] object_wrench   # N: wrench the grasps apply on the object about its centre of mass, world
                                       # frame: the sum of the arms' grasp wrenches (moved to the centre of mass)
geometry_msgs/Wrench[] bearing_wrench  # N: the rest of the wrench the object requires, which no grasp transmits in
                                       # the model (planar systems: force along z, moments about x and y, e.g. the
                                       # weight when gravity is along the joint axes): the joint bearings carry it;
                                       # zero for spatial systems
float64 max_abs_effort_ratio      # max over arms, joints, samples of |effort| / limit
float64 max_internal_force        # N: largest norm of an internal force
float64 max_closure_position_residual     # m: largest gap between the arms' views of the object
float64 max_closure_orientation_residual  # rad
