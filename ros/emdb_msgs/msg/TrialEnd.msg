# The end of one trial (one row of trials.csv).
std_msgs/Header header
uint32 iteration            # global iteration count at the end of the trial
uint32 trial                # trial number (1-based)
uint32 iterations           # iterations the trial took
bool finished               # the trial reached its goal (false: cut off by the iteration limit)
