<?xml version="1.0"?>
<!--
  The paper's redundant planar three-link arm (Hogan 1985, Fig. 2b and Fig. 5b-d): uniform
  rods of one density and cross section with lengths in the ratio 1 : 2 : 3, so their masses
  are in the same ratio. Lengths 0.2, 0.4, 0.6 m; masses 1, 2, 3 kg; inertia m L^2 / 12.
-->
<robot name="planar3">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.1 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.0033333333333333335" iyz="0" izz="0.0033333333333333335"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.2 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.02666666666666667" iyz="0" izz="0.02666666666666667"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.3 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.09"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.2 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0.6 0 0"/>
  </joint>
</robot>
