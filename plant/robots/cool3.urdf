<?xml version="1.0"?>
<!-- cool3: a three-joint anthropomorphic arm (base yaw, shoulder, elbow) with XM430-class
     servos and links of about 0.2 m and 0.3 kg. q = 0 points the arm straight up. -->
<robot name="cool3">
  <link name="base"/>
  <joint name="base_yaw" type="revolute">
    <parent link="base"/>
    <child link="turret"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="turret">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="1.2e-4" iyy="1.2e-4" izz="1.0e-4" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.005 0 0.10" rpy="0 0 0"/>
      <mass value="0.30"/>
      <inertia ixx="1.05e-3" iyy="1.05e-3" izz="6.0e-5" ixy="0" ixz="2.0e-5" iyz="0"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <mass value="0.30"/>
      <inertia ixx="1.05e-3" iyy="1.05e-3" izz="6.0e-5" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="forearm"/>
    <child link="tool"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="2.0e-6" iyy="2.0e-6" izz="2.0e-6" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
