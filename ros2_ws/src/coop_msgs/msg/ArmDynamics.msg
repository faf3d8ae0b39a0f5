# Closed-chain dynamics of one arm over a whole plan (N samples).
# Per-sample arrays are sample-major: value[k * n + j] for sample k, joint j.
string arm
string[] joint_names              # n joint names, as in the arm's model
string grasp_type                 # "rigid" (force + moment) or "point" (force only)
float64[] effort                  # N x n joint torques, N.m
float64[] effort_limit            # n torque limits, N.m
float64[] peak_ratio              # n values: max over samples of |effort| / limit
uint32[] over_limit_samples       # indices of samples where any |effort| > limit
# Wrench this arm applies ON the object at its grasp point, world frame
# (force N, torque N.m), per sample; total = manipulating + internal.
geometry_msgs/Wrench[] wrench
geometry_msgs/Wrench[] wrench_manipulating   # share of the object's required wrench (G^+ W_obj)
geometry_msgs/Wrench[] wrench_internal       # squeezing/twisting part, in null(G)
