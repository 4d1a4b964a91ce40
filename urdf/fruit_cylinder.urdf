<?xml version="1.0"?>
<!-- An upright cylindrical fruit. Parameters: radius, length (m), mass (kg), inertia (kg m^2), colour. -->
<robot name="fruit">
  <link name="fruit">
    <contact><lateral_friction value="0.9"/><rolling_friction value="0.002"/><spinning_friction value="0.002"/></contact>
    <inertial><mass value="${mass}"/><inertia ixx="${ixx}" ixy="0" ixz="0" iyy="${ixx}" iyz="0" izz="${izz}"/></inertial>
    <visual><geometry><cylinder radius="${radius}" length="${length}"/></geometry><material name="skin"><color rgba="${rgba}"/></material></visual>
    <collision><geometry><cylinder radius="${radius}" length="${length}"/></geometry></collision>
  </link>
</robot>
