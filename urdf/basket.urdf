<?xml version="1.0"?>
<!-- Basket on a pedestal: 24 x 24 cm with walls. Origin on the floor under its centre.
     Parameters: pedestal, floor and wall heights, colour. -->
<robot name="basket">
  <link name="basket">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 ${pedestal_centre_z}"/><geometry><box size="0.1 0.1 ${pedestal_length}"/></geometry>
      <material name="stand"><color rgba="0.3 0.3 0.3 1"/></material></visual>
    <visual><origin xyz="0 0 ${floor_centre_z}"/><geometry><box size="0.24 0.24 0.02"/></geometry>
      <material name="basket"><color rgba="${rgba}"/></material></visual>
    <collision><origin xyz="0 0 ${floor_centre_z}"/><geometry><box size="0.24 0.24 0.02"/></geometry></collision>
    <visual><origin xyz="0.115 0 ${wall_centre_z}"/><geometry><box size="0.01 0.24 ${wall}"/></geometry><material name="basket"/></visual>
    <collision><origin xyz="0.115 0 ${wall_centre_z}"/><geometry><box size="0.01 0.24 ${wall}"/></geometry></collision>
    <visual><origin xyz="-0.115 0 ${wall_centre_z}"/><geometry><box size="0.01 0.24 ${wall}"/></geometry><material name="basket"/></visual>
    <collision><origin xyz="-0.115 0 ${wall_centre_z}"/><geometry><box size="0.01 0.24 ${wall}"/></geometry></collision>
    <visual><origin xyz="0 0.115 ${wall_centre_z}"/><geometry><box size="0.24 0.01 ${wall}"/></geometry><material name="basket"/></visual>
    <collision><origin xyz="0 0.115 ${wall_centre_z}"/><geometry><box size="0.24 0.01 ${wall}"/></geometry></collision>
    <visual><origin xyz="0 -0.115 ${wall_centre_z}"/><geometry><box size="0.24 0.01 ${wall}"/></geometry><material name="basket"/></visual>
    <collision><origin xyz="0 -0.115 ${wall_centre_z}"/><geometry><box size="0.24 0.01 ${wall}"/></geometry></collision>
  </link>
</robot>
