<?xml version="1.0"?>
<!-- generated from map1.yaml by tools/build_worlds.py; do not edit -->
<robot name="map1">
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
      <origin xyz="10 7.35 -0.05" rpy="0 0 0"/>
      <geometry><box size="22.15 16.85 0.1"/></geometry>
      <material name="floor"/>
    </visual>
    <collision>
      <origin xyz="10 7.35 -0.05" rpy="0 0 0"/>
      <geometry><box size="22.15 16.85 0.1"/></geometry>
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
      <geometry><box size="20.15 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="20.15 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_0_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_0_0"/>
    <origin xyz="10 0 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_1_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="14.85 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="14.85 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_1_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_1_0"/>
    <origin xyz="20 7.35 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_2_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="20.15 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="20.15 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_2_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_2_0"/>
    <origin xyz="10 14.7 1.25" rpy="0 0 3.141593"/>
  </joint>
  <link name="wall_3_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="14.85 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="14.85 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_3_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_3_0"/>
    <origin xyz="0 7.35 1.25" rpy="0 0 -1.570796"/>
  </joint>
  <link name="wall_4_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="4.475 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="4.475 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_4_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_4_0"/>
    <origin xyz="2.1625 6 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_4_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="8.8 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="8.8 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_4_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_4_1"/>
    <origin xyz="10 6 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_4_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="4.475 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="4.475 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_4_2_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_4_2"/>
    <origin xyz="17.8375 6 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_5_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2.975 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2.975 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_5_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_5_0"/>
    <origin xyz="1.4125 8.2 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_5_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.3 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.3 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_5_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_5_1"/>
    <origin xyz="6.75 8.2 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_5_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.3 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.3 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_5_2_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_5_2"/>
    <origin xyz="13.25 8.2 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_5_3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2.975 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2.975 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_5_3_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_5_3"/>
    <origin xyz="18.5875 8.2 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_6_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2.475 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2.475 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_6_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_6_0"/>
    <origin xyz="10 1.1625 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_6_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2.475 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2.475 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_6_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_6_1"/>
    <origin xyz="10 4.8375 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_7_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="6.65 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="6.65 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_7_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_7_0"/>
    <origin xyz="7 11.45 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_8_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="6.65 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="6.65 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_8_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_8_0"/>
    <origin xyz="13 11.45 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="ceiling">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="22.15 16.85 0.1"/></geometry>
      <material name="ceiling"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="22.15 16.85 0.1"/></geometry>
    </collision>
  </link>
  <joint name="ceiling_joint" type="fixed">
    <parent link="floor"/>
    <child link="ceiling"/>
    <origin xyz="10 7.35 2.55" rpy="0 0 0"/>
  </joint>
</robot>
