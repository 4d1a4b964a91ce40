# Lockstep clock (emdb_msgs): the simulated time after the step; collision names what the robot touched ("" none).
builtin_interfaces/Time clock
string collision
