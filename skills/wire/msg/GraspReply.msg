# Hand service reply (emdb_msgs): status is a skills.driver GraspStatus for attach ("" otherwise), object_name the
# object attached or let go ("" none), and what each hand holds afterwards.
string status
string object_name
float64 distance_m
string message
string left_held
string right_held
