# Scene operator reply (emdb_msgs): ok, a message when not, and the name made (place_fruit) or a JSON text.
bool ok
string message
string text
