# The get_result service request rosidl generates for an action.
unique_identifier_msgs/UUID goal_id
