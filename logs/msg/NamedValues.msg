# Named scalars of one iteration: reward sensors, rewards, activations of goals / drives / policies, node counts.
# The order of the entries is stable within a topic of a run: every name seen before keeps its index (NaN when it
# has no value at this iteration) and new names are appended, so a plot of values[i] follows one name.
std_msgs/Header header
uint32 iteration            # global iteration count of the run (1-based)
uint32 trial                # trial the iteration belongs to
NamedValue[] values         # the values, in the topic's stable order
