# Scene operator service (emdb_msgs): op is home, remove_objects, place_fruit, set_button_light or state.
string op
string[] names
float64[] values
string shape
bool on
