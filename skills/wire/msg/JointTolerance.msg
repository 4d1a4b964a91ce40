# control_msgs/msg/JointTolerance (control_msgs 4.x, ROS 2 Humble), verbatim field list.
string name
float64 position
float64 velocity
float64 acceleration
