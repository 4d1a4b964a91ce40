# vision_msgs/msg/ObjectHypothesis (vision_msgs 4.x, ROS 2 Humble).
string class_id
float64 score
