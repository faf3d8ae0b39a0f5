# How the simulated arms (coop_sim) tracked one motion: published when both
# arms' trajectories have ended. Errors are the largest over the motion, of
# the simulated state against the trajectories' reference as the controllers
# interpolate it (and the object pose that reference implies).

uint8 STATUS_DONE = 0            # the motion ran to its end
uint8 STATUS_REPLACED = 1        # a newer trajectory replaced it before its end (the controller's rule)
uint8 STATUS_REJECTED = 2        # a trajectory was not executed: message says why; the arms stayed held

std_msgs/Header header           # stamp = the motion's start (the trajectories' header.stamp)
string plan_id                   # from the plan summary with that stamp; "" if none was seen
uint8 status
string message                   # for STATUS_REJECTED: what was wrong and what is accepted
string[] arm_names
float64[] max_joint_error        # per arm, rad: max over joints and time of |q_ref - q|
float64 max_object_position_error     # m
float64 max_object_orientation_error  # rad; NaN where the object's rotation is free (point grasps at its centre)
float64 final_object_position_error   # m, at the motion's end
uint32 saturated_steps           # control steps in which some motor was commanded beyond its effort limit
uint32 steps                     # control steps of the motion
float64 duration                 # s, simulated
float64 real_time_factor         # simulated s per wall s over the motion
string feed_forward              # where the feed-forward effort came from: "points" or "<rule>" (computed by the node)
