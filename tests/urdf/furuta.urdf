<?xml version="1.0"?>
<robot name="furuta">
  <!-- tests/test_obstacles.py: a spatial arm (joint 1 about z, actuated; joint 2 about the arm, passive), a Furuta pendulum hanging at q = 0 -->
  <link name="base"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0.15 0 0"/><mass value="0.5"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="arm"/><child link="pendulum"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
  </joint>
  <link name="pendulum">
    <inertial><origin xyz="0 0 -0.15"/><mass value="0.2"/>
      <inertia ixx="0.0015" ixy="0" ixz="0" iyy="0.0015" iyz="0" izz="1e-5"/></inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="pendulum"/><child link="tip"/><origin xyz="0 0 -0.3"/>
  </joint>
  <link name="tip"/>
  <transmission name="t1"><type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="m1"><mechanicalReduction>1</mechanicalReduction></actuator></transmission>
</robot>
