# Lockstep clock (emdb_msgs): let duration_s of simulated time pass (0: only publish the current state).
float64 duration_s
