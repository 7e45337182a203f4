<?xml version="1.0"?>
<!-- Test robot for the Pinocchio cross-check: a floating base (root link) with a fixed payload and a
     serial arm of 3 revolute joints with skewed axes, rotated joint origins, off-axis centres of mass,
     rotated inertial frames and products of inertia. Not a real vehicle. -->
<robot name="test-3dof-skewed">
  <link name="base">
    <inertial>
      <origin xyz="0.01 -0.02 0.015" rpy="0.1 -0.05 0.2"/>
      <mass value="2.1"/>
      <inertia ixx="0.031" ixy="0.001" ixz="-0.0005" iyy="0.029" iyz="0.0007" izz="0.052"/>
    </inertial>
  </link>
  <joint name="payload_mount" type="fixed">
    <parent link="base"/>
    <child link="payload"/>
    <origin xyz="-0.05 0.03 -0.08" rpy="0.0 0.3 -0.4"/>
  </joint>
  <link name="payload">
    <inertial>
      <origin xyz="0.02 0.0 -0.01" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="2e-4" ixy="0" ixz="0" iyy="3e-4" iyz="0" izz="1.5e-4"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0.12 0.01 -0.06" rpy="0.2 0.1 -0.3"/>
    <axis xyz="0.9 0.3 -0.2"/>
    <limit lower="-3" upper="3" effort="5" velocity="5"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.01 0.02 -0.03" rpy="0.3 0.2 0.1"/>
      <mass value="0.15"/>
      <inertia ixx="4e-5" ixy="5e-6" ixz="-3e-6" iyy="5e-5" iyz="2e-6" izz="3e-5"/>
    </inertial>
  </link>
  <joint name="j2" type="continuous">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0.02 -0.01 -0.07" rpy="-0.4 0.25 0.15"/>
    <axis xyz="0.1 1.0 0.35"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0.14 0.015 -0.01" rpy="0.05 -0.1 0.2"/>
      <mass value="0.2"/>
      <inertia ixx="2e-5" ixy="1e-6" ixz="0" iyy="1.1e-3" iyz="-2e-6" izz="1.09e-3"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0.28 0.0 0.01" rpy="0.1 -0.2 0.5"/>
    <axis xyz="-0.3 0.2 1.0"/>
    <limit lower="-2" upper="2" effort="3" velocity="5"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0.05 -0.01 0.02" rpy="0 0.4 0"/>
      <mass value="0.08"/>
      <inertia ixx="1e-5" ixy="0" ixz="1e-6" iyy="6e-5" iyz="0" izz="5.5e-5"/>
    </inertial>
  </link>
</robot>
