<?xml version="1.0"?>
<!-- generated from map2.yaml by tools/build_worlds.py; do not edit -->
<robot name="map2">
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
      <origin xyz="17 13 -0.05" rpy="0 0 0"/>
      <geometry><box size="36.15 28.15 0.1"/></geometry>
      <material name="floor"/>
    </visual>
    <collision>
      <origin xyz="17 13 -0.05" rpy="0 0 0"/>
      <geometry><box size="36.15 28.15 0.1"/></geometry>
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
      <geometry><box size="34.15 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="34.15 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_0_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_0_0"/>
    <origin xyz="17 0 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_1_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="26.15 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="26.15 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_1_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_1_0"/>
    <origin xyz="34 13 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_2_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="34.15 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="34.15 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_2_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_2_0"/>
    <origin xyz="17 26 1.25" rpy="0 0 3.141593"/>
  </joint>
  <link name="wall_3_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="26.15 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="26.15 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_3_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_3_0"/>
    <origin xyz="0 13 1.25" rpy="0 0 -1.570796"/>
  </joint>
  <link name="wall_4_0">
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
  <joint name="wall_4_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_4_0"/>
    <origin xyz="1.4125 8 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_4_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.8 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.8 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_4_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_4_1"/>
    <origin xyz="7 8 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_4_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.8 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.8 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_4_2_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_4_2"/>
    <origin xyz="14 8 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_4_3">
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
  <joint name="wall_4_3_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_4_3"/>
    <origin xyz="19.5875 8 1.25" rpy="0 0 0"/>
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
    <origin xyz="1.4125 10.4 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_5_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.8 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.8 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_5_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_5_1"/>
    <origin xyz="7 10.4 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_5_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.8 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.8 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_5_2_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_5_2"/>
    <origin xyz="14 10.4 1.25" rpy="0 0 0"/>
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
    <origin xyz="19.5875 10.4 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_6_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_6_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_6_0"/>
    <origin xyz="7 1.6625 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_6_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_6_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_6_1"/>
    <origin xyz="7 6.3375 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_7_0">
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
  <joint name="wall_7_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_7_0"/>
    <origin xyz="14 4 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_8_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_8_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_8_0"/>
    <origin xyz="21 1.6625 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_8_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_8_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_8_1"/>
    <origin xyz="21 6.3375 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_9_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.75 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.75 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_9_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_9_0"/>
    <origin xyz="21 13.2 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_10_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.975 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.975 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_10_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_10_0"/>
    <origin xyz="23.9125 16 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_10_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.975 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.975 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_10_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_10_1"/>
    <origin xyz="31.0875 16 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_11_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="7.75 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="7.75 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_11_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_11_0"/>
    <origin xyz="7 14.2 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_12_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="7.75 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="7.75 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_12_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_12_0"/>
    <origin xyz="14 14.2 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_13_0">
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
  <joint name="wall_13_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_13_0"/>
    <origin xyz="1.4125 18 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_13_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="12.8 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="12.8 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_13_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_13_1"/>
    <origin xyz="10.5 18 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_13_2">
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
  <joint name="wall_13_2_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_13_2"/>
    <origin xyz="19.5875 18 1.25" rpy="0 0 0"/>
  </joint>
  <link name="wall_14_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_14_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_14_0"/>
    <origin xyz="10.5 19.6625 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_14_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_14_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_14_1"/>
    <origin xyz="10.5 24.3375 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_15_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.475 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="5.475 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_15_0_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_15_0"/>
    <origin xyz="21 18.6625 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="wall_15_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.475 0.15 2.5"/></geometry>
    </collision>
  </link>
  <joint name="wall_15_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="wall_15_1"/>
    <origin xyz="21 24.3375 1.25" rpy="0 0 1.570796"/>
  </joint>
  <link name="person_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="1.8"/></geometry>
      <material name="person"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="1.8"/></geometry>
    </collision>
  </link>
  <joint name="person_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="person_1"/>
    <origin xyz="24.5 4 0.9" rpy="0 0 0"/>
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
    <origin xyz="28 4 0.5" rpy="0 0 0.349066"/>
  </joint>
  <link name="barrier_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2 0.1 1.2"/></geometry>
      <material name="barrier"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2 0.1 1.2"/></geometry>
    </collision>
  </link>
  <joint name="barrier_1_joint" type="fixed">
    <parent link="floor"/>
    <child link="barrier_1"/>
    <origin xyz="31.5 4 0.6" rpy="0 0 1.570796"/>
  </joint>
  <link name="barrier_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2 0.1 1.2"/></geometry>
      <material name="barrier"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2 0.1 1.2"/></geometry>
    </collision>
  </link>
  <joint name="barrier_2_joint" type="fixed">
    <parent link="floor"/>
    <child link="barrier_2"/>
    <origin xyz="24.5 12 0.6" rpy="0 0 0"/>
  </joint>
  <link name="person_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="1.8"/></geometry>
      <material name="person"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="1.8"/></geometry>
    </collision>
  </link>
  <joint name="person_2_joint" type="fixed">
    <parent link="floor"/>
    <child link="person_2"/>
    <origin xyz="28 12 0.9" rpy="0 0 0"/>
  </joint>
  <link name="cube_2">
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
  <joint name="cube_2_joint" type="fixed">
    <parent link="floor"/>
    <child link="cube_2"/>
    <origin xyz="31.5 12 0.5" rpy="0 0 0"/>
  </joint>
  <link name="cube_3">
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
  <joint name="cube_3_joint" type="fixed">
    <parent link="floor"/>
    <child link="cube_3"/>
    <origin xyz="25 21 0.5" rpy="0 0 0.785398"/>
  </joint>
  <link name="person_3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="1.8"/></geometry>
      <material name="person"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="1.8"/></geometry>
    </collision>
  </link>
  <joint name="person_3_joint" type="fixed">
    <parent link="floor"/>
    <child link="person_3"/>
    <origin xyz="30 21.5 0.9" rpy="0 0 0"/>
  </joint>
  <link name="barrier_3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2 0.1 1.2"/></geometry>
      <material name="barrier"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2 0.1 1.2"/></geometry>
    </collision>
  </link>
  <joint name="barrier_3_joint" type="fixed">
    <parent link="floor"/>
    <child link="barrier_3"/>
    <origin xyz="33.875 21 0.6" rpy="0 0 1.570796"/>
  </joint>
  <link name="cube_4">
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
  <joint name="cube_4_joint" type="fixed">
    <parent link="floor"/>
    <child link="cube_4"/>
    <origin xyz="0.575 0.575 0.5" rpy="0 0 0"/>
  </joint>
  <link name="person_4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="1.8"/></geometry>
      <material name="person"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="1.8"/></geometry>
    </collision>
  </link>
  <joint name="person_4_joint" type="fixed">
    <parent link="floor"/>
    <child link="person_4"/>
    <origin xyz="17.5 3 0.9" rpy="0 0 0"/>
  </joint>
  <link name="barrier_4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2 0.1 1.2"/></geometry>
      <material name="barrier"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2 0.1 1.2"/></geometry>
    </collision>
  </link>
  <joint name="barrier_4_joint" type="fixed">
    <parent link="floor"/>
    <child link="barrier_4"/>
    <origin xyz="10.5 14.2 0.6" rpy="0 0 0"/>
  </joint>
  <link name="person_5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="1.8"/></geometry>
      <material name="person"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="1.8"/></geometry>
    </collision>
  </link>
  <joint name="person_5_joint" type="fixed">
    <parent link="floor"/>
    <child link="person_5"/>
    <origin xyz="3 22 0.9" rpy="0 0 0"/>
  </joint>
  <link name="cube_5">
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
  <joint name="cube_5_joint" type="fixed">
    <parent link="floor"/>
    <child link="cube_5"/>
    <origin xyz="5.25 25.425 0.5" rpy="0 0 0"/>
  </joint>
  <link name="barrier_5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2 0.1 1.2"/></geometry>
      <material name="barrier"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="2 0.1 1.2"/></geometry>
    </collision>
  </link>
  <joint name="barrier_5_joint" type="fixed">
    <parent link="floor"/>
    <child link="barrier_5"/>
    <origin xyz="15.75 22 0.6" rpy="0 0 0.785398"/>
  </joint>
  <link name="ceiling">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="36.15 28.15 0.1"/></geometry>
      <material name="ceiling"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="36.15 28.15 0.1"/></geometry>
    </collision>
  </link>
  <joint name="ceiling_joint" type="fixed">
    <parent link="floor"/>
    <child link="ceiling"/>
    <origin xyz="17 13 2.55" rpy="0 0 0"/>
  </joint>
</robot>
