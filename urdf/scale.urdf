<?xml version="1.0"?>
<!-- Scale: a static plate with a 1.2 cm lip so round fruit stay on it. Origin at the plate's bottom centre.
     It weighs what rests on it from contact forces (twin/pybullet_driver.py). Parameters: size, half size, lip height. -->
<robot name="scale">
  <link name="plate">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 0.015"/><geometry><box size="${size} ${size} 0.03"/></geometry>
      <material name="steel"><color rgba="0.75 0.78 0.82 1"/></material></visual>
    <collision><origin xyz="0 0 0.015"/><geometry><box size="${size} ${size} 0.03"/></geometry></collision>
    <visual><origin xyz="${half} 0 ${lip_z}"/><geometry><box size="0.01 ${size} 0.012"/></geometry>
      <material name="lip"><color rgba="0.3 0.3 0.35 1"/></material></visual>
    <collision><origin xyz="${half} 0 ${lip_z}"/><geometry><box size="0.01 ${size} 0.012"/></geometry></collision>
    <visual><origin xyz="-${half} 0 ${lip_z}"/><geometry><box size="0.01 ${size} 0.012"/></geometry><material name="lip"/></visual>
    <collision><origin xyz="-${half} 0 ${lip_z}"/><geometry><box size="0.01 ${size} 0.012"/></geometry></collision>
    <visual><origin xyz="0 ${half} ${lip_z}"/><geometry><box size="${size} 0.01 0.012"/></geometry><material name="lip"/></visual>
    <collision><origin xyz="0 ${half} ${lip_z}"/><geometry><box size="${size} 0.01 0.012"/></geometry></collision>
    <visual><origin xyz="0 -${half} ${lip_z}"/><geometry><box size="${size} 0.01 0.012"/></geometry><material name="lip"/></visual>
    <collision><origin xyz="0 -${half} ${lip_z}"/><geometry><box size="${size} 0.01 0.012"/></geometry></collision>
  </link>
</robot>
