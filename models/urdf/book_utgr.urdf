<?xml version="1.0"?>
<robot name="book_utgr">
  <!-- Source: book Table 3.3, section 3.3. the three-link gymnast robot (UTGR), vertical, joint 1 passive (the hands on the bar), joints 2 and 3 actuated -->
  <!-- Vertical plane: joint axes +y, links along +z at q = 0 (straight up), gravity -z. Passive joints: joint1. -->
  <link name="base"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.17" rpy="0 0 0"/>
      <mass value="1.258"/>
      <inertia ixx="0.0121" ixy="0" ixz="0" iyy="0.0121" iyz="0" izz="0.0121"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.34" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.145" rpy="0 0 0"/>
      <mass value="5.686"/>
      <inertia ixx="0.0398" ixy="0" ixz="0" iyy="0.0398" iyz="0" izz="0.0398"/>
    </inertial>
  </link>
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.29" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.26" rpy="0 0 0"/>
      <mass value="2.162"/>
      <inertia ixx="0.0487" ixy="0" ixz="0" iyy="0.0487" iyz="0" izz="0.0487"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0 0 0.52" rpy="0 0 0"/>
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
</robot>
