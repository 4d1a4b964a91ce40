# The send_goal service request rosidl generates for an action (what `_action/send_goal` carries).
unique_identifier_msgs/UUID goal_id
control_msgs/action/FollowJointTrajectory_Goal goal
