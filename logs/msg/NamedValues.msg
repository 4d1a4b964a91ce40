# Named scalars of one iteration: reward sensors, rewards, activations of goals / drives / policies, node counts.
std_msgs/Header header
uint32 iteration            # global iteration count of the run (1-based)
uint32 trial                # trial the iteration belongs to
string[] names              # one name per value
float64[] values            # the values, same order as names
