# Collision check service (emdb_msgs): the robot at these joint positions, others as measured; nothing moves.
string[] names
float64[] positions
string[] allowed
