# Scene operator service (emdb_msgs, the twin only): op (home, remove_objects, place_fruit, set_button_light,
# arrange, add, reset_joints, set_state, describe) with its arguments as a JSON object in text.
string op
string text
