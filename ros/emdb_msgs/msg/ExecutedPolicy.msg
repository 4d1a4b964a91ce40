# One executed policy and its outcome.
std_msgs/Header header
uint32 iteration            # global iteration count of the run (1-based)
uint32 trial                # trial the iteration belongs to
uint32 iteration_in_trial   # iteration count inside the trial (1-based)
uint8 stage                 # curriculum stage 1-4
string policy               # policy name (twin.policies.POLICY_NAMES or an intrinsic one)
bool success                # the policy's precondition held / the skill succeeded
string reason               # why the world reported that outcome (empty when not recorded)
