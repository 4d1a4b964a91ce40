# The 10-D normalised percept around one executed policy (twin.percept.PERCEPT_FIELDS order).
std_msgs/Header header
uint32 iteration            # global iteration count of the run (1-based)
uint32 trial                # trial the iteration belongs to
string[] field_names        # name of each percept channel, same order as the value arrays
float64[] before            # percept before the policy ran, each value in [0, 1]
float64[] after             # percept after the policy ran, each value in [0, 1]
