<?xml version="1.0"?>
<!-- One XL330 driving a pendulum: 0.49 kg at 0.10 m (the rig of datasets/xl330-pendulum).
     q = 0 hangs straight down; the axis is horizontal (y), gravity is -z. -->
<robot name="pendulum1">
  <link name="base"/>
  <joint name="pendulum" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="0.52" velocity="10.8"/>
  </joint>
  <link name="arm">
    <inertial>
      <origin xyz="0 0 -0.10" rpy="0 0 0"/>
      <mass value="0.49"/>
      <inertia ixx="2.0e-5" iyy="2.0e-5" izz="2.0e-5" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
