<?xml version="1.0"?>
<!-- Two joints in a vertical plane (a double pendulum): q = 0 hangs straight down. -->
<robot name="planar2">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 -0.10" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="8.5e-4" iyy="8.5e-4" izz="5.0e-5" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper"/>
    <child link="lower"/>
    <origin xyz="0 0 -0.20" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="lower">
    <inertial>
      <origin xyz="0 0 -0.10" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="8.5e-4" iyy="8.5e-4" izz="5.0e-5" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="lower"/>
    <child link="tool"/>
    <origin xyz="0 0 -0.20" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
