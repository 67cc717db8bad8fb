<?xml version="1.0"?>
<robot name="book_acrobot_3_2">
  <!-- Source: book Table 3.2. the small Acrobot of the rewinding method, vertical, joint 1 passive -->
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
      <origin xyz="0 0 0.073" rpy="0 0 0"/>
      <mass value="0.105"/>
      <inertia ixx="0.00010396" ixy="0" ixz="0" iyy="0.00010396" iyz="0" izz="0.00010396"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.109" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.1075" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="0.00030817" ixy="0" ixz="0" iyy="0.00030817" iyz="0" izz="0.00030817"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="0 0 0.215" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
  <transmission name="joint2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint2"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint2_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
