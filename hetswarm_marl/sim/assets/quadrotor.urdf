<?xml version="1.0"?>
<!-- HetSwarm-MARL quadrotor: Crazyflie-2.x-class ("CF2X") rigid body.
     Mass and inertia as published for the CF2X; collision: one cheap cylinder (r 0.06 m, l 0.025 m).
     Motors are not links: the flight controller applies the four rotor thrusts at the arm tips. -->
<robot name="hetswarm_quadrotor">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.027"/>
      <inertia ixx="1.4e-5" ixy="0" ixz="0" iyy="1.4e-5" iyz="0" izz="2.17e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.025"/></geometry>
      <material name="dark"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.025"/></geometry>
    </collision>
  </link>
</robot>
