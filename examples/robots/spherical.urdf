<?xml version="1.0"?>
<!--
  The paper's spherical-coordinate manipulator (Hogan 1985, Fig. 4): base yaw about z,
  shoulder pitch (positive raises the arm), prismatic reach along the arm.
  Shoulder 0.4 m above the base; forearm a uniform rod of 0.6 m and 3 kg whose far end is
  the tip when the reach is zero. Turret 5 kg with 0.05 kg m^2 about z; boom 2 kg at the
  shoulder with 0.02 kg m^2 about every axis.
-->
<robot name="spherical">
  <link name="base"/>
  <link name="turret">
    <inertial>
      <mass value="5.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
  </link>
  <link name="boom">
    <inertial>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.3 0 0"/>
      <mass value="3.0"/>
      <!-- 3.0 * 0.6^2 / 12 -->
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.09"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="yaw" type="revolute">
    <parent link="base"/>
    <child link="turret"/>
    <origin xyz="0 0 0.4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="100" velocity="2"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <joint name="pitch" type="revolute">
    <parent link="turret"/>
    <child link="boom"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="1.2" effort="100" velocity="2"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <joint name="reach" type="prismatic">
    <parent link="boom"/>
    <child link="forearm"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.3" effort="200" velocity="0.5"/>
    <dynamics damping="5" friction="1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="forearm"/>
    <child link="tip"/>
    <origin xyz="0.6 0 0"/>
  </joint>
</robot>
