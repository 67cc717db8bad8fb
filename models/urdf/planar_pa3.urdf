<?xml version="1.0"?>
<robot name="planar_pa3">
  <!-- Source: book section 4.4 (n = 4); parameters: planner's choice. planar four-link PA^3 in a horizontal plane, joint 1 passive; four uniform 1 kg, 0.75 m rods (parameters chosen by planner: the book's 4.4 gives none in the file) -->
  <!-- Horizontal plane: joint axes +z, links along +y at q = 0. Passive joints: joint1. -->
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
      <origin xyz="0 0.375 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.046875" ixy="0" ixz="0" iyy="0.046875" iyz="0" izz="0.046875"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.75 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0.375 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.046875" ixy="0" ixz="0" iyy="0.046875" iyz="0" izz="0.046875"/>
    </inertial>
  </link>
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0.75 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0.375 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.046875" ixy="0" ixz="0" iyy="0.046875" iyz="0" izz="0.046875"/>
    </inertial>
  </link>
  <joint name="joint4" type="continuous">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0.75 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0.375 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.046875" ixy="0" ixz="0" iyy="0.046875" iyz="0" izz="0.046875"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link4"/>
    <child link="tip"/>
    <origin xyz="0 0.75 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
  <transmission name="joint2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint2"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint2_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="joint3_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint3"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint3_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="joint4_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint4"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint4_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
