<?xml version="1.0"?>
<!-- Table: a top plate on four legs. Origin on the floor under the table centre. Parameters: depth, width, top and leg placement. -->
<robot name="table">
  <link name="top">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 ${top_centre_z}"/><geometry><box size="${depth} ${width} 0.04"/></geometry>
      <material name="wood"><color rgba="0.72 0.56 0.38 1"/></material></visual>
    <collision><origin xyz="0 0 ${top_centre_z}"/><geometry><box size="${depth} ${width} 0.04"/></geometry></collision>
    <visual><origin xyz="${leg_x} ${leg_y} ${leg_centre_z}"/><geometry><box size="0.05 0.05 ${leg_length}"/></geometry>
      <material name="leg"><color rgba="0.35 0.3 0.25 1"/></material></visual>
    <visual><origin xyz="-${leg_x} ${leg_y} ${leg_centre_z}"/><geometry><box size="0.05 0.05 ${leg_length}"/></geometry>
      <material name="leg"/></visual>
    <visual><origin xyz="${leg_x} -${leg_y} ${leg_centre_z}"/><geometry><box size="0.05 0.05 ${leg_length}"/></geometry>
      <material name="leg"/></visual>
    <visual><origin xyz="-${leg_x} -${leg_y} ${leg_centre_z}"/><geometry><box size="0.05 0.05 ${leg_length}"/></geometry>
      <material name="leg"/></visual>
  </link>
</robot>
