# Statistics of the search over trajectory shapes.
uint32 iterations        # optimiser iterations (all starts)
uint32 evaluations       # shapes evaluated
uint32 feasible_evaluations
uint32 starts            # multi-start count
float64 wall_time        # s, planning wall time
uint32 seed              # random seed used
string stop_reason       # converged | max_iterations | max_seconds | cancelled
