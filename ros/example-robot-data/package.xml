<?xml version="1.0"?>
<!-- A stand-in for ROS 1: the twin's URDF names its meshes package://example-robot-data/robots/..., while the
     example-robot-data 6.0.0 share folder's own package.xml names itself example_robot_descriptions, so rospack
     cannot find "example-robot-data" there. Link the installed robots/ folder here and put this folder on
     ROS_PACKAGE_PATH (docs/viewing.md, "Meshes"). ROS 2 needs no stand-in: the ament index of the installed
     package registers the name example-robot-data. -->
<package format="2">
  <name>example-robot-data</name>
  <version>6.0.0</version>
  <description>Stand-in that resolves package://example-robot-data/ to the meshes of the installed example-robot-data
    (robots/ is a symbolic link made once, see docs/viewing.md).</description>
  <maintainer email="emdb-twin@example.org">emdb-twin</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
