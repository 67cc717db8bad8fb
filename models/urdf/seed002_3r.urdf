<?xml version="1.0"?>
<robot name="seed002_3r">
  <!-- Source: seed 002, Table 1 (link 1 and 2 masses: planner's choice). 3R arm in a horizontal plane, joints 1 and 2 active, joint 3 passive; link 3 a uniform 1 kg, 1 m rod (center of percussion 2/3 m from joint 3); links 1 and 2 (1.5 m, masses not given by the seed) chosen as uniform 2 kg rods -->
  <!-- Horizontal plane: joint axes +z, links along +y at q = 0. Passive joints: joint3. -->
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
      <origin xyz="0 0.75 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.375" ixy="0" ixz="0" iyy="0.375" iyz="0" izz="0.375"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 1.5 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0.75 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.375" ixy="0" ixz="0" iyy="0.375" iyz="0" izz="0.375"/>
    </inertial>
  </link>
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 1.5 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0.5 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0833333333333" ixy="0" ixz="0" iyy="0.0833333333333" iyz="0" izz="0.0833333333333"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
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
