<?xml version="1.0"?>
<robot name="single_link">
  <!-- Source: book (2.43) and Fig. 2.14; parameters: planner's choice. one uniform 1 kg, 1 m rod on an actuated joint, vertical, q = 0 straight up: the link of book Fig. 2.14 / (2.43), rigid here (a problem file's robot.flexible adds the motor and the spring); the book gives no numbers -->
  <!-- Vertical plane: joint axes +y, links along +z at q = 0 (straight up), gravity -z. Passive joints: none. -->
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
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0833333333333" ixy="0" ixz="0" iyy="0.0833333333333" iyz="0" izz="0.0833333333333"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link1"/>
    <child link="tip"/>
    <origin xyz="0 0 1" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
  <transmission name="joint1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint1_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
