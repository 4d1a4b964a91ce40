# A change of the long-term memory: a node created, a link created or a goal learned.
std_msgs/Header header
uint32 iteration            # global iteration count at which the event happened
string kind                 # node_created, link_created or goal_learned
string node                 # name of the node concerned
string node_type            # its type (goal, drive, p_node, c_node, policy, ...)
string target               # the other end of a link (empty otherwise)
string origin               # what produced it (e.g. top_down, bottom_up; empty when unknown)
float64 confidence          # confidence attached to the event (0 when not applicable)
