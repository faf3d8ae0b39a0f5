# What was asked of the planner and what came out; published latched on
# /coop/plan_summary after every request (successful or not).
std_msgs/Header header            # stamp: plan start time (same as the trajectories'); frame_id: world
string plan_id                    # unique id of the plan ("" if the request failed before planning)
string scenario
uint8 criterion                   # PlanTransfer request constant CRITERION_*
float64 mu                        # weight of time vs torque, (0, 1)
float64 alpha                     # weight of torque vs power, [0, 1]
uint8 mode                        # PlanTransfer request constant MODE_*
geometry_msgs/Pose start          # object pose at t = 0, world frame (m)
geometry_msgs/Pose goal           # object pose at t = T, world frame (m)
bool success
uint8 error_code                  # coop_msgs/PlanError constant
string message
string warm_start                 # plan_id the search started from ("": a cold search; the message says if that
                                  # plan's shape failed here and the search ran cold)
bool partial                      # best plan so far (cancelled / budget exhausted)
float64 transfer_time             # T, s
float64 criterion_value           # F(T) of the chosen criterion (s for minimum time)
string distribution_rule          # load-distribution rule the plan's torques assume: torque_optimal, or
                                  # torque_qp where it squeezes the object (dynamic mode: the torque limits
                                  # hold under it; kinematic mode limits no torque; "" if the request failed)
TimeBounds bounds
SearchStats stats
string[] arm_names
# What rebuilds the plan's continuous motion from the recording alone (coop_record.reconstruct, with
# /coop/system_description): the spline of the object's coordinates in normalised time lambda = t / T
uint32 knots                      # interior knots K
string knot_spacing               # their lambdas: "uniform" (k / (K + 1)) or "cosine"
float64[] knot_values             # K x d values of the object's coordinates at the interior knots, knot-major
uint32 knot_dimension             # d
float64[] internal                # the planned internal wrench's parameters, flattened ([] when none is planned)
uint32[] internal_shape           # their array's shape
# Collisions (no geometry configured: clearance_min = inf, closest_pair empty)
float64 clearance                 # m asked between every checked pair of collision bodies
float64 clearance_min             # m: the closest checked pair's distance over the plan (final grid)
string[] closest_pair             # that pair's two bodies (<arm>/<link>, the object's or an obstacle's name)
float64 closest_time              # s after the start when they are closest
