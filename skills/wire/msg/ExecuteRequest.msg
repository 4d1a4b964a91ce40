# Lockstep FollowJointTrajectory goal (emdb_msgs): run the parts last published on the controllers'
# joint_trajectory topics with this header stamp as one trajectory over joint_names, with these tolerances;
# allowed_contacts are objects the robot may touch. time_from_start_s repeats the points' times as float64 (a
# Duration is rounded to the nanosecond; the simulator uses these exact times so a served run is the in-process one).
builtin_interfaces/Time stamp
string[] joint_names
float64[] goal_tolerance
float64 goal_time_tolerance_s
string[] allowed_contacts
float64[] time_from_start_s
