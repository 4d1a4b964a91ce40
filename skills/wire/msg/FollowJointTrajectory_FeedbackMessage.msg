# The feedback topic message rosidl generates for an action (what `_action/feedback` carries).
unique_identifier_msgs/UUID goal_id
control_msgs/action/FollowJointTrajectory_Feedback feedback
