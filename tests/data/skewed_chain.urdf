<?xml version="1.0"?>
<!-- Test chain: skewed axes, rpy offsets, masses on fixed links (folded into their parent),
     a continuous joint, a massless intermediate link, and a tool frame with mass. -->
<robot name="skewed_chain">
  <link name="world"/>
  <joint name="mount" type="fixed">
    <parent link="world"/><child link="pedestal"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.1 0.2 0.3"/>
  </joint>
  <link name="pedestal">
    <inertial><origin xyz="0 0 0.1"/><mass value="7.0"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="pedestal"/><child link="l1"/>
    <origin xyz="0 0 0.25" rpy="0 0 0.4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0.05 0.02 0.1" rpy="0.3 -0.2 0.1"/><mass value="3.2"/>
      <inertia ixx="0.05" ixy="0.002" ixz="-0.001" iyy="0.04" iyz="0.003" izz="0.03"/></inertial>
  </link>
  <joint name="l1_bracket" type="fixed">
    <parent link="l1"/><child link="bracket"/>
    <origin xyz="0.1 0.05 0.2" rpy="0.5 0.1 -0.3"/>
  </joint>
  <link name="bracket">
    <inertial><origin xyz="0.02 0 0.01" rpy="0 0.4 0"/><mass value="1.1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.008"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="bracket"/><child link="l2"/>
    <origin xyz="0.0 0.1 0.05" rpy="-0.2 0.3 0.1"/>
    <axis xyz="1 1 0"/>
    <limit lower="-2" upper="2" effort="100" velocity="2"/>
  </joint>
  <link name="l2"/>
  <joint name="l2_spacer" type="fixed">
    <parent link="l2"/><child link="l2_arm"/>
    <origin xyz="0.3 0 0" rpy="0 0 0.2"/>
  </joint>
  <link name="l2_arm">
    <inertial><origin xyz="0.1 0 0"/><mass value="2.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial>
  </link>
  <joint name="j3" type="continuous">
    <parent link="l2_arm"/><child link="l3"/>
    <origin xyz="0.25 0 0" rpy="0 -0.5 0"/>
    <axis xyz="0 -0.6 0.8"/>
  </joint>
  <link name="l3">
    <inertial><origin xyz="0.08 0.01 -0.02"/><mass value="1.5"/>
      <inertia ixx="0.004" ixy="0.0005" ixz="0" iyy="0.01" iyz="0" izz="0.011"/></inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="l3"/><child link="tool"/>
    <origin xyz="0.2 0.03 0" rpy="0 0 0.7"/>
  </joint>
  <link name="tool">
    <inertial><origin xyz="0.01 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/></inertial>
  </link>
</robot>
