# action_msgs/srv/CancelGoal request (ROS 2 Humble): a zero goal id and a zero stamp cancel every goal; a zero id
# and a stamp cancel the goals accepted at or before it; an id cancels that goal (and those before a given stamp).
action_msgs/GoalInfo goal_info
