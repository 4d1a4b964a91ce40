# vision_msgs/msg/Detection3DArray (vision_msgs 4.x, ROS 2 Humble).
std_msgs/Header header
vision_msgs/Detection3D[] detections
