# vision_msgs/msg/Detection3D (vision_msgs 4.x, ROS 2 Humble).
std_msgs/Header header
vision_msgs/ObjectHypothesisWithPose[] results
vision_msgs/BoundingBox3D bbox
string id
