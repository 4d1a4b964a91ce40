# The simulator's lockstep clock (emdb_msgs, sim/step): the simulated time after the step, and whether a trajectory
# goal is still executing (a step ends early when the executing goals end).
builtin_interfaces/Time clock
bool executing
