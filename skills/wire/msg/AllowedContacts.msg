# The simulator's contact monitor (emdb_msgs, sim/allowed_contacts): objects the robot may touch during the goals
# accepted after this request (a real robot has no such setting: its safety layer judges contacts itself).
string[] names
