# Lockstep clock (emdb_msgs): the simulated time after the step.
builtin_interfaces/Time clock
