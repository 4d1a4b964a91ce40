# The send_goal service response rosidl generates for an action.
bool accepted
builtin_interfaces/Time stamp
