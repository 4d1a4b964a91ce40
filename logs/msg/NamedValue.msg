# One named scalar (an entry of NamedValues).
string name                 # what the value is (a reward sensor, goal, drive, policy or node type)
float64 value               # its value (NaN: the name had no value at this iteration)
