<?xml version="1.0"?>
<robot name="seed003_arm">
  <!-- Source: seed 003, Table 1. gravity-free two-link arm, joint 1 active, joint 2 passive (with a brake) -->
  <!-- Horizontal plane: joint axes +z, links along +y at q = 0. Passive joints: joint2. -->
  <link name="base"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0.108 0" rpy="0 0 0"/>
      <mass value="0.994"/>
      <inertia ixx="0.027" ixy="0" ixz="0" iyy="0.027" iyz="0" izz="0.027"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.262 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0.237 0" rpy="0 0 0"/>
      <mass value="0.932"/>
      <inertia ixx="0.0322" ixy="0" ixz="0" iyy="0.0322" iyz="0" izz="0.0322"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="0 0.464 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
  <transmission name="joint1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint1_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
