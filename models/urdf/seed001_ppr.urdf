<?xml version="1.0"?>
<robot name="seed001_ppr">
  <!-- Source: seed 001, section 2.2 (m1 = m2 = m3 = 1 kg, l = 1 m; I3 inferred). PPR arm in a horizontal plane: two actuated prismatic joints (x, then y, carriages of 1 kg), a passive revolute joint carrying a 1 kg link with its COM 1 m from the joint (I3 = 0: the seed gives none; zero reproduces its printed chained-form states) -->
  <!-- Horizontal plane: 2 prismatic carriage(s) along x, y, then joint axes +z, links along +x at q = 0. Passive joints: joint3. -->
  <link name="base"/>
  <joint name="joint1" type="prismatic">
    <parent link="base"/>
    <child link="carriage1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="carriage1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="joint2" type="prismatic">
    <parent link="carriage1"/>
    <child link="carriage2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="carriage2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="joint3" type="continuous">
    <parent link="carriage2"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 1 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link1"/>
    <child link="tip"/>
    <origin xyz="0 1 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
  <transmission name="joint1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint1_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="joint2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint2"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint2_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
