# The send_goal service request rosidl generates for the speech action.
unique_identifier_msgs/UUID goal_id
emdb_msgs/action/Say_Goal goal
