<?xml version="1.0"?>
<robot name="seed001_icebot">
  <!-- Source: seed 001, section 3.2 (three equal bars; m = 1 kg and L = 1 m assumed, J = m L^2/6 inferred: it gives the seed's momentum function s2). icebot: three equal bars (1 kg, 1 m, COM at the middle, J = m L^2/6) joined end to end by two actuated revolute joints, floating freely in a horizontal plane: the free end of bar 1 on massless passive x and y carriages, bar 1's angle a passive joint (the seed's theta), then the joint angles psi1, psi2 -->
  <!-- Horizontal plane: 2 prismatic carriage(s) along x, y, then joint axes +z, links along +x at q = 0. Passive joints: joint1, joint2, joint3. -->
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
      <mass value="0"/>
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
      <mass value="0"/>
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
      <origin xyz="0 0.5 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.166666666667" ixy="0" ixz="0" iyy="0.166666666667" iyz="0" izz="0.166666666667"/>
    </inertial>
  </link>
  <joint name="joint4" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 1 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0.5 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.166666666667" ixy="0" ixz="0" iyy="0.166666666667" iyz="0" izz="0.166666666667"/>
    </inertial>
  </link>
  <joint name="joint5" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 1 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0.5 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.166666666667" ixy="0" ixz="0" iyy="0.166666666667" iyz="0" izz="0.166666666667"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0 1 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
  <transmission name="joint4_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint4"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint4_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="joint5_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint5"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint5_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
