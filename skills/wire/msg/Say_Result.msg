# The speech action's result (emdb_msgs/action/Say): the text spoken and a warning or error message ("" none).
string text
string msg
