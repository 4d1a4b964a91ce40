# The get_result service response rosidl generates for the speech action.
int8 status
emdb_msgs/action/Say_Result result
