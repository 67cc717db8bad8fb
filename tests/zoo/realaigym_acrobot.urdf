<?xml version="1.0"?>
<!-- Double pendulum in the style of the RealAIGym double_pendulum benchmark URDFs (hand-written
     for the planner robot zoo; the parameters are of that size, not copied from a release):
     the base joint is fixed to a parent link `world` that this file does not declare, both
     revolute joints carry +-3.1415926 limits, only the elbow has a <transmission> (Acrobot),
     and the inertials sit off the joint frames at the centres of mass. Convention of that
     benchmark: q = 0 hangs straight down (links along -z), the upright goal is q = (pi, 0). -->
<robot name="realaigym_acrobot">
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.1"/></geometry>
    </visual>
  </link>
  <joint name="base_weld" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="upper_link">
    <inertial>
      <origin xyz="0 0 -0.275" rpy="0 0 0"/>
      <mass value="0.608"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.0005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder length="0.3" radius="0.01"/></geometry>
    </visual>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="upper_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1415926" upper="3.1415926" effort="1.5" velocity="30"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="lower_link">
    <inertial>
      <origin xyz="0 0 -0.166" rpy="0 0 0"/>
      <mass value="0.63"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder length="0.2" radius="0.01"/></geometry>
    </visual>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_link"/>
    <child link="lower_link"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1415926" upper="3.1415926" effort="1.5" velocity="30"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="ee_link"/>
  <joint name="ee_joint" type="fixed">
    <parent link="lower_link"/>
    <child link="ee_link"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
  </joint>
  <transmission name="elbow_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="elbow">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="elbow_motor">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
</robot>
