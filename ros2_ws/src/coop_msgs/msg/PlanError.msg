# Error codes of the planning service and action (field error_code of
# PlanTransfer's response and result, and of PlanSummary). One code per kind
# of failure; the accompanying message says what was wrong and what is accepted.
uint8 OK = 0
uint8 UNKNOWN_SCENARIO = 1        # scenario name not in the configuration
uint8 NON_FINITE = 2              # a NaN or infinite number in the request
uint8 BAD_QUATERNION = 3          # zero or non-unit quaternion (|q| must be 1 within 1e-3; it is normalised)
uint8 NOT_PLANAR = 4              # pose has z, roll or pitch on a planar system
uint8 UNREACHABLE = 5             # start or goal out of an arm's reach
uint8 JOINT_LIMIT = 6             # start or goal needs a joint beyond its position range
uint8 STATIC_OVERLOAD = 7         # holding the object at rest already exceeds a torque limit
uint8 START_EQUALS_GOAL = 8       # nothing to plan
uint8 BAD_CRITERION = 9           # unknown criterion, mu outside (0, 1) or alpha outside [0, 1]
uint8 BAD_KNOTS = 10              # number of knots out of range, or an unknown knot spacing
uint8 BAD_BUDGET = 11             # iterations or seconds out of range
uint8 BAD_SAMPLE_PERIOD = 12      # sample period out of range
uint8 SAMPLE_PERIOD_TOO_LONG = 13 # sample period longer than the planned transfer
uint8 INFEASIBLE = 14             # no shape found that satisfies every limit
uint8 BUSY = 15                   # another request is being planned (policy: answered at once)
uint8 CANCELLED = 16              # cancelled before any feasible shape was found
uint8 BAD_MODE = 17               # unknown mode
uint8 MISSING_POSE = 18           # a start pose without a goal or a goal without a start (library requests)
uint8 START_STATE_MISSING = 19    # start_from_current: no joint state received for some joints (named)
uint8 STALE_STATE = 20            # start_from_current: the newest joint state is older than max_state_age
uint8 START_MOVING = 21           # start_from_current: the arms are moving (plans start from rest)
uint8 START_STATE_INCONSISTENT = 22  # start_from_current: the arms do not hold one object, or another IK branch
uint8 BAD_START_DELAY = 23        # start_delay out of range
uint8 IN_COLLISION = 24           # start or goal already closer than the clearance (the pair and distance named)
uint8 COLLISION = 25              # no collision-free plan found within the budget (the closest pair and where named)
uint8 BAD_CLEARANCE = 26          # clearance out of range
uint8 UNKNOWN_PLAN = 27           # warm_start names no plan the node keeps, or a plan of another system
uint8 INTERNAL_ERROR = 255        # a bug: please report it with the request

uint8 code
