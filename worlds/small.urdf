<?xml version="1.0"?>
<!-- generated from small.yaml by tools/build_worlds.py; do not edit -->
<robot name="small">
  <material name="floor"><color rgba="0.55 0.55 0.52 1"/></material>
  <material name="ceiling"><color rgba="0.9 0.9 0.9 0.15"/></material>
  <material name="wall"><color rgba="0.82 0.80 0.74 1"/></material>
  <material name="person"><color rgba="0.85 0.45 0.25 1"/></material>
  <material name="cube"><color rgba="0.30 0.50 0.80 1"/></material>
  <material name="barrier"><color rgba="0.90 0.75 0.15 1"/></material>
  <link name="floor">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="4 2.5 -0.05" rpy="0 0 0"/>
      <geometry><box size="10.15 7.15 0.1"/></geometry>
      <material name="floor"/>
    </visual>
    <collision>
      <origin xyz="4 2.5 -0.05" rpy="0 0 0"/>
      <geometry><box size="10.15 7.15 0.1"/></geometry>
    </collision>
  </link>
  <link name="wall_0_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="8.15 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="8.15 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_0_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_0_0"/>
    <origin xyz="4 0 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_1_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.15 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.15 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_1_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_1_0"/>
    <origin xyz="8 2.5 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_2_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="8.15 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="8.15 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_2_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_2_0"/>
    <origin xyz="4 5 1.25" rpy="0 0 3.141593"/>
  </joint>
  <link name="wall_3_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.15 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.15 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_3_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_3_0"/>
    <origin xyz="0 2.5 1.25" rpy="0 0 -1.570796"/>
  </joint>
  <link name="wall_4_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="1.975 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="1.975 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_4_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_4_0"/>
    <origin xyz="4 0.9125 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_4_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="1.975 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="1.975 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_4_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_4_1"/>
    <origin xyz="4 4.0875 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="cube_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="1 1 1"/></geometry>
      <material name="cube"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="1 1 1"/></geometry>
    </collision>
  </link>
  <joint name="cube_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="cube_1"/>
    <origin xyz="6 2.5 0.5" rpy="0 0 0"/>
  </joint>
  <link name="ceiling">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="10.15 7.15 0.1"/></geometry>
      <material name="ceiling"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="10.15 7.15 0.1"/></geometry>
    </collision>
  </link>
  <joint name="ceiling_joint" type="fixed">
    <parent link="floor"/>
    <child link="ceiling"/>
    <origin xyz="4 2.5 2.55" rpy="0 0 0"/>
  </joint>
</robot>
