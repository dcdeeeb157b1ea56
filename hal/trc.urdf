<?xml version="1.0"?>
<robot name="trc">
  <!-- TRC mobile robot (Hailu and Sommer, 'Learning by Biasing', Fig. 1).
       Written by urdf/make_trc_urdf.py; edit that and regenerate. -->
  <material name="body"><color rgba="0.75 0.75 0.70 1"/></material>
  <material name="rubber"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="sonar"><color rgba="0.9 0.7 0.1 1"/></material>
  <material name="bumper"><color rgba="0.8 0.1 0.1 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="30"/>
      <inertia ixx="1.20625" ixy="0" ixz="0" iyy="1.20625" iyz="0" izz="1.8"/>
    </inertial>
    <visual><geometry><box size="0.6 0.6 0.35"/></geometry><material name="body"/></visual>
    <collision><geometry><box size="0.6 0.6 0.35"/></geometry></collision>
  </link>
  <link name="left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00230938" ixy="0" ixz="0" iyy="0.00421875" iyz="0" izz="0.00230938"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="1.570796 0 0"/><geometry><cylinder radius="0.075" length="0.04"/></geometry><material name="rubber"/></visual>
    <collision><geometry><sphere radius="0.075"/></geometry></collision>
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/><spinning_friction value="0.0"/></contact>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.25 -0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" velocity="20"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00230938" ixy="0" ixz="0" iyy="0.00421875" iyz="0" izz="0.00230938"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="1.570796 0 0"/><geometry><cylinder radius="0.075" length="0.04"/></geometry><material name="rubber"/></visual>
    <collision><geometry><sphere radius="0.075"/></geometry></collision>
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/><spinning_friction value="0.0"/></contact>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.25 -0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" velocity="20"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="front_caster">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/>
    </inertial>
    <visual><geometry><sphere radius="0.025"/></geometry><material name="rubber"/></visual>
    <collision><geometry><sphere radius="0.025"/></geometry></collision>
    <contact><lateral_friction value="0.0"/><rolling_friction value="0.0"/><spinning_friction value="0.0"/></contact>
  </link>
  <joint name="front_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="front_caster"/>
    <origin xyz="0.250000 0.000000 -0.198000" rpy="0 0 0.000000"/>
  </joint>
  <link name="rear_caster">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/>
    </inertial>
    <visual><geometry><sphere radius="0.025"/></geometry><material name="rubber"/></visual>
    <collision><geometry><sphere radius="0.025"/></geometry></collision>
    <contact><lateral_friction value="0.0"/><rolling_friction value="0.0"/><spinning_friction value="0.0"/></contact>
  </link>
  <joint name="rear_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="rear_caster"/>
    <origin xyz="-0.250000 0.000000 -0.198000" rpy="0 0 0.000000"/>
  </joint>
  <link name="sonar_right_corner_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_right_corner_0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_right_corner_0"/>
    <origin xyz="0.031531 -0.300000 0.075000" rpy="0 0 -1.466077"/>
  </joint>
  <link name="sonar_right_corner_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_right_corner_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_right_corner_1"/>
    <origin xyz="0.097476 -0.300000 0.075000" rpy="0 0 -1.256637"/>
  </joint>
  <link name="sonar_right_corner_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_right_corner_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_right_corner_2"/>
    <origin xyz="0.173205 -0.300000 0.075000" rpy="0 0 -1.047198"/>
  </joint>
  <link name="sonar_right_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_right_0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_right_0"/>
    <origin xyz="0.270121 -0.300000 0.075000" rpy="0 0 -0.837758"/>
  </joint>
  <link name="sonar_right_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_right_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_right_1"/>
    <origin xyz="0.300000 -0.217963 0.075000" rpy="0 0 -0.628319"/>
  </joint>
  <link name="sonar_right_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_right_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_right_2"/>
    <origin xyz="0.300000 -0.133569 0.075000" rpy="0 0 -0.418879"/>
  </joint>
  <link name="sonar_front_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_front_0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_front_0"/>
    <origin xyz="0.300000 -0.063767 0.075000" rpy="0 0 -0.209440"/>
  </joint>
  <link name="sonar_front_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_front_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_front_1"/>
    <origin xyz="0.300000 0.000000 0.075000" rpy="0 0 0.000000"/>
  </joint>
  <link name="sonar_front_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_front_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_front_2"/>
    <origin xyz="0.300000 0.063767 0.075000" rpy="0 0 0.209440"/>
  </joint>
  <link name="sonar_left_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_left_0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_left_0"/>
    <origin xyz="0.300000 0.133569 0.075000" rpy="0 0 0.418879"/>
  </joint>
  <link name="sonar_left_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_left_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_left_1"/>
    <origin xyz="0.300000 0.217963 0.075000" rpy="0 0 0.628319"/>
  </joint>
  <link name="sonar_left_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_left_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_left_2"/>
    <origin xyz="0.270121 0.300000 0.075000" rpy="0 0 0.837758"/>
  </joint>
  <link name="sonar_left_corner_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_left_corner_0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_left_corner_0"/>
    <origin xyz="0.173205 0.300000 0.075000" rpy="0 0 1.047198"/>
  </joint>
  <link name="sonar_left_corner_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_left_corner_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_left_corner_1"/>
    <origin xyz="0.097476 0.300000 0.075000" rpy="0 0 1.256637"/>
  </joint>
  <link name="sonar_left_corner_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual><origin xyz="-0.005 0 0" rpy="0 1.570796 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry><material name="sonar"/></visual>
  </link>
  <joint name="sonar_left_corner_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="sonar_left_corner_2"/>
    <origin xyz="0.031531 0.300000 0.075000" rpy="0 0 1.466077"/>
  </joint>
  <link name="bumper_right_corner">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1.88333e-06" ixy="0" ixz="0" iyy="9.88333e-06" iyz="0" izz="8.01667e-06"/>
    </inertial>
    <visual><geometry><box size="0.31 0.01 0.15"/></geometry><material name="bumper"/></visual>
    <collision><geometry><box size="0.31 0.01 0.15"/></geometry></collision>
  </link>
  <joint name="bumper_right_corner_joint" type="fixed">
    <parent link="base_link"/>
    <child link="bumper_right_corner"/>
    <origin xyz="0.155000 -0.305000 -0.100000" rpy="0 0 0.000000"/>
  </joint>
  <link name="bumper_right">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="5.20833e-06" ixy="0" ixz="0" iyy="1.88333e-06" iyz="0" izz="3.34167e-06"/>
    </inertial>
    <visual><geometry><box size="0.01 0.2 0.15"/></geometry><material name="bumper"/></visual>
    <collision><geometry><box size="0.01 0.2 0.15"/></geometry></collision>
  </link>
  <joint name="bumper_right_joint" type="fixed">
    <parent link="base_link"/>
    <child link="bumper_right"/>
    <origin xyz="0.305000 -0.200000 -0.100000" rpy="0 0 0.000000"/>
  </joint>
  <link name="bumper_front">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="5.20833e-06" ixy="0" ixz="0" iyy="1.88333e-06" iyz="0" izz="3.34167e-06"/>
    </inertial>
    <visual><geometry><box size="0.01 0.2 0.15"/></geometry><material name="bumper"/></visual>
    <collision><geometry><box size="0.01 0.2 0.15"/></geometry></collision>
  </link>
  <joint name="bumper_front_joint" type="fixed">
    <parent link="base_link"/>
    <child link="bumper_front"/>
    <origin xyz="0.305000 0.000000 -0.100000" rpy="0 0 0.000000"/>
  </joint>
  <link name="bumper_left">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="5.20833e-06" ixy="0" ixz="0" iyy="1.88333e-06" iyz="0" izz="3.34167e-06"/>
    </inertial>
    <visual><geometry><box size="0.01 0.2 0.15"/></geometry><material name="bumper"/></visual>
    <collision><geometry><box size="0.01 0.2 0.15"/></geometry></collision>
  </link>
  <joint name="bumper_left_joint" type="fixed">
    <parent link="base_link"/>
    <child link="bumper_left"/>
    <origin xyz="0.305000 0.200000 -0.100000" rpy="0 0 0.000000"/>
  </joint>
  <link name="bumper_left_corner">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1.88333e-06" ixy="0" ixz="0" iyy="9.88333e-06" iyz="0" izz="8.01667e-06"/>
    </inertial>
    <visual><geometry><box size="0.31 0.01 0.15"/></geometry><material name="bumper"/></visual>
    <collision><geometry><box size="0.31 0.01 0.15"/></geometry></collision>
  </link>
  <joint name="bumper_left_corner_joint" type="fixed">
    <parent link="base_link"/>
    <child link="bumper_left_corner"/>
    <origin xyz="0.155000 0.305000 -0.100000" rpy="0 0 0.000000"/>
  </joint>
</robot>
