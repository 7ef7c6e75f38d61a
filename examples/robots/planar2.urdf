<?xml version="1.0"?>
<!--
  The paper's planar two-link arm (Hogan 1985, Fig. 2a; the SCARA-like mechanism of the
  eq. (12) experiments): two uniform rods, revolute joints about z, links in the x-y plane.
  upper: 0.5 m, 2.0 kg; fore: 0.4 m, 1.5 kg. A thin uniform rod of mass m and length L has
  its centre of mass at L/2 and inertia m L^2 / 12 about transverse axes through it.
  Equivalent to Chain::planar(&[PlanarLink::uniform(0.5, 2.0), PlanarLink::uniform(0.4, 1.5)], g).
-->
<robot name="planar2">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <!-- 2.0 * 0.5^2 / 12 -->
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.041666666666666664" iyz="0" izz="0.041666666666666664"/>
    </inertial>
  </link>
  <link name="fore">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- 1.5 * 0.4^2 / 12 -->
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="50" velocity="3"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/>
    <child link="fore"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="30" velocity="3"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="fore"/>
    <child link="tip"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
</robot>
