<?xml version="1.0"?>
<!-- Button: a fixed housing, a spring cap (prismatic joint, held up by a weak motor in the driver) and a light
     whose colour the driver switches. Origin at the housing's bottom centre on the table. -->
<robot name="button">
  <link name="housing">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 0.015"/><geometry><cylinder radius="0.04" length="0.03"/></geometry>
      <material name="housing"><color rgba="0.15 0.15 0.15 1"/></material></visual>
    <collision><origin xyz="0 0 0.015"/><geometry><cylinder radius="0.04" length="0.03"/></geometry></collision>
  </link>
  <link name="cap">
    <inertial><origin xyz="0 0 0.01"/><mass value="0.02"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
    <visual><origin xyz="0 0 0.01"/><geometry><cylinder radius="0.025" length="0.02"/></geometry>
      <material name="cap"><color rgba="0.85 0.1 0.1 1"/></material></visual>
    <collision><origin xyz="0 0 0.01"/><geometry><cylinder radius="0.025" length="0.02"/></geometry></collision>
  </link>
  <joint name="cap_joint" type="prismatic">
    <parent link="housing"/><child link="cap"/><origin xyz="0 0 0.03"/><axis xyz="0 0 1"/>
    <limit lower="-0.015" upper="0.0" effort="10" velocity="1"/>
  </joint>
  <link name="light">
    <inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>
    <visual><origin xyz="0 0 0.02"/><geometry><sphere radius="0.02"/></geometry>
      <material name="light_off"><color rgba="0.25 0.25 0.25 1"/></material></visual>
  </link>
  <joint name="light_joint" type="fixed">
    <parent link="housing"/><child link="light"/><origin xyz="0.09 0 0.0"/>
  </joint>
</robot>
