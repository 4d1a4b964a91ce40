# The simulator's lockstep clock (emdb_msgs, sim/step): let duration_s of simulated time pass, running the accepted
# trajectory goals (0: only publish the current state).
float64 duration_s
