# Lockstep FollowJointTrajectory goal (emdb_msgs): run the parts last published on the controllers'
# joint_trajectory topics with this header stamp as one trajectory over joint_names, with these tolerances;
# allowed_contacts are objects the robot may touch.
builtin_interfaces/Time stamp
string[] joint_names
float64[] goal_tolerance
float64 goal_time_tolerance_s
string[] allowed_contacts
