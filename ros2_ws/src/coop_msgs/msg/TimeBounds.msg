# Bounds on the transfer time T of one trajectory shape (method.md sec. 4).
# All times in seconds. The admissible set is
# I_ad = [max(t_velocity, t_acceleration, t_torque_lower), t_torque_upper].

uint8 BINDING_NONE = 0          # no plan
uint8 BINDING_VELOCITY = 1      # T = t_velocity: a joint reaches its velocity limit
uint8 BINDING_ACCELERATION = 2  # T = t_acceleration
uint8 BINDING_TORQUE = 3        # T = t_torque_lower
uint8 BINDING_CRITERION = 4     # T is the criterion's interior optimum, no limit is reached
uint8 BINDING_TORQUE_UPPER = 5  # T = t_torque_upper (gravity-dominated: slower would overload)

float64 t_velocity        # lower bound from joint velocity limits
float64 t_acceleration    # lower bound from joint acceleration limits (0 if none given)
float64 t_torque_lower    # lower bound from joint torque limits (0 in kinematic mode)
float64 t_torque_upper    # upper bound from joint torque limits (inf if none)
uint8 binding             # which bound the chosen T sits on (BINDING_*)
string binding_detail     # e.g. "arm1 joint arm1_joint2 velocity at lambda=0.43"
