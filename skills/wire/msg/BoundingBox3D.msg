# vision_msgs/msg/BoundingBox3D (vision_msgs 4.x, ROS 2 Humble).
geometry_msgs/Pose center
geometry_msgs/Vector3 size
