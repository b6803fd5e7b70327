<?xml version="1.0"?>
<!-- A four-wheel skid-steer base: 0.50 m x 0.30 m x 0.12 m chassis (8 kg) and four
     wheels of radius 0.08 m and width 0.06 m (0.5 kg each), wheelbase 0.32 m,
     track 0.40 m (wheel centres); 10 kg in all.
     Primitive geometry only. Frames: base_link at the chassis centre, on the
     wheel axles (0.08 m above the ground), x forward, y left, z up.
     Part of the formation testbed (robots/skid_steer/README.md). -->
<robot name="skid_steer_4wd">
  <material name="body"><color rgba="0.85 0.55 0.10 1"/></material>
  <material name="tyre"><color rgba="0.15 0.15 0.15 1"/></material>

  <link name="base_link">
    <visual>
      <geometry><box size="0.5 0.3 0.12"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <geometry><box size="0.5 0.3 0.12"/></geometry>
    </collision>
    <inertial>
      <mass value="8.0"/>
      <!-- solid box: m (b^2 + c^2) / 12 -->
      <inertia ixx="0.0696" ixy="0" ixz="0" iyy="0.176267" iyz="0" izz="0.226667"/>
    </inertial>
  </link>

  <link name="front_left_wheel_link">
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.06"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.06"/></geometry>
    </collision>
    <inertial>
      <mass value="0.5"/>
      <!-- solid cylinder: m r^2 / 2 about the axle, m (3 r^2 + w^2) / 12 across -->
      <inertia ixx="0.00095" ixy="0" ixz="0" iyy="0.0016" iyz="0" izz="0.00095"/>
    </inertial>
  </link>
  <joint name="front_left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="front_left_wheel_link"/>
    <origin xyz="0.16 0.2 0"/>
    <axis xyz="0 1 0"/>
    <!-- a geared DC motor: 5 N m peak at the wheel, 20 rad/s (1.6 m/s at the rim) -->
    <limit effort="5" velocity="20"/>
  </joint>
  <link name="rear_left_wheel_link">
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.06"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.06"/></geometry>
    </collision>
    <inertial>
      <mass value="0.5"/>
      <!-- solid cylinder: m r^2 / 2 about the axle, m (3 r^2 + w^2) / 12 across -->
      <inertia ixx="0.00095" ixy="0" ixz="0" iyy="0.0016" iyz="0" izz="0.00095"/>
    </inertial>
  </link>
  <joint name="rear_left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rear_left_wheel_link"/>
    <origin xyz="-0.16 0.2 0"/>
    <axis xyz="0 1 0"/>
    <!-- a geared DC motor: 5 N m peak at the wheel, 20 rad/s (1.6 m/s at the rim) -->
    <limit effort="5" velocity="20"/>
  </joint>
  <link name="front_right_wheel_link">
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.06"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.06"/></geometry>
    </collision>
    <inertial>
      <mass value="0.5"/>
      <!-- solid cylinder: m r^2 / 2 about the axle, m (3 r^2 + w^2) / 12 across -->
      <inertia ixx="0.00095" ixy="0" ixz="0" iyy="0.0016" iyz="0" izz="0.00095"/>
    </inertial>
  </link>
  <joint name="front_right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="front_right_wheel_link"/>
    <origin xyz="0.16 -0.2 0"/>
    <axis xyz="0 1 0"/>
    <!-- a geared DC motor: 5 N m peak at the wheel, 20 rad/s (1.6 m/s at the rim) -->
    <limit effort="5" velocity="20"/>
  </joint>
  <link name="rear_right_wheel_link">
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.06"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.06"/></geometry>
    </collision>
    <inertial>
      <mass value="0.5"/>
      <!-- solid cylinder: m r^2 / 2 about the axle, m (3 r^2 + w^2) / 12 across -->
      <inertia ixx="0.00095" ixy="0" ixz="0" iyy="0.0016" iyz="0" izz="0.00095"/>
    </inertial>
  </link>
  <joint name="rear_right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rear_right_wheel_link"/>
    <origin xyz="-0.16 -0.2 0"/>
    <axis xyz="0 1 0"/>
    <!-- a geared DC motor: 5 N m peak at the wheel, 20 rad/s (1.6 m/s at the rim) -->
    <limit effort="5" velocity="20"/>
  </joint>
</robot>
