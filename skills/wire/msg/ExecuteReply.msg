# Lockstep FollowJointTrajectory result (emdb_msgs): a skills.driver TrajectoryStatus, why, measured minus goal
# positions, the robot time it took and the clock after it.
string status
string message
float64[] final_error
float64 duration_s
builtin_interfaces/Time clock
