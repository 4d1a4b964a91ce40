<?xml version="1.0"?>
<!-- A round fruit. Parameters: radius (m), mass (kg), inertia (kg m^2), colour. -->
<robot name="fruit">
  <link name="fruit">
    <contact><lateral_friction value="0.9"/><rolling_friction value="0.002"/><spinning_friction value="0.002"/></contact>
    <inertial><mass value="${mass}"/><inertia ixx="${inertia}" ixy="0" ixz="0" iyy="${inertia}" iyz="0" izz="${inertia}"/></inertial>
    <visual><geometry><sphere radius="${radius}"/></geometry><material name="skin"><color rgba="${rgba}"/></material></visual>
    <collision><geometry><sphere radius="${radius}"/></geometry></collision>
  </link>
</robot>
