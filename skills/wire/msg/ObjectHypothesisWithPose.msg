# vision_msgs/msg/ObjectHypothesisWithPose (vision_msgs 4.x, ROS 2 Humble).
vision_msgs/ObjectHypothesis hypothesis
geometry_msgs/PoseWithCovariance pose
