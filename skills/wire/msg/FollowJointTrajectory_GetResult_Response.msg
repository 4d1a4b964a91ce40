# The get_result service response rosidl generates for an action: an action_msgs/GoalStatus status and the result.
int8 status
control_msgs/action/FollowJointTrajectory_Result result
