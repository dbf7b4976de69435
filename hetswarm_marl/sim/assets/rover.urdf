<?xml version="1.0"?>
<!-- HetSwarm-MARL rover: differential drive, two driven wheels and two passive casters.
     Chassis 0.36 x 0.26 x 0.08 m, 3 kg, with explicit inertia; wheels and casters collide as
     spheres (the cheapest wheel-ground contact in Bullet). The base frame is the chassis centre,
     0.10 m above the ground when resting. Casters belong to the chassis link, whose friction is
     set to zero at load time, so they slide freely. -->
<robot name="hetswarm_rover">
  <link name="chassis">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.0185" ixy="0" ixz="0" iyy="0.0340" iyz="0" izz="0.0493"/>
    </inertial>
    <visual>
      <geometry><box size="0.36 0.26 0.08"/></geometry>
      <material name="blue"><color rgba="0.1 0.3 0.9 1"/></material>
    </visual>
    <collision>
      <geometry><box size="0.36 0.26 0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.14 0 -0.075" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.14 0 -0.075" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <link name="left_wheel">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="2.0e-4" ixy="0" ixz="0" iyy="2.5e-4" iyz="0" izz="2.0e-4"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
      <material name="black"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <link name="right_wheel">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="2.0e-4" ixy="0" ixz="0" iyy="2.5e-4" iyz="0" izz="2.0e-4"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
      <material name="black"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="chassis"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.15 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="chassis"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.15 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
</robot>
