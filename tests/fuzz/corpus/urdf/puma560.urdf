<?xml version="1.0"?>
<!--
  Unimation PUMA 560, the standard-DH parameter set of Corke & Armstrong-Helouvry (ICRA 1994),
  as tabulated in docs/PUMA560.md (see docs/MODEL.md).

  Frame convention: link<i> is DH frame i-1 turned by theta_i about its z axis, so that
  DH frame i = link<i> * Tz(d_i) Tx(a_i) Rx(alpha_i). Joint i+1's origin in link<i> is that
  fixed transform; joint angles mean exactly what they mean in the DH model (no offsets).
  Inertial elements are the DH link-frame COM and inertia (about the COM) expressed in link<i>.

  Limits: position limits are the published ones. Velocity, acceleration and effort limits are
  the project's choice (not part of the published set); docs/MODEL.md gives the reasoning.
  Motor data (rotor inertia Jm, gear ratio G, motor-side viscous B and Coulomb Tc) live in the
  <transmission> elements in the form Drake reads (drake:rotor_inertia, drake:gear_ratio);
  friction and acceleration limits use the lvictl: namespace. urdfdom ignores all of these;
  model/urdf_extras.cc reads them.
-->
<robot name="puma560" xmlns:drake="http://drake.mit.edu" xmlns:lvictl="https://github.com/lvictl/lvictl">
  <link name="base_link"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.0 0.0 0.67183" rpy="1.5707963267948966 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.35" iyz="0" izz="0"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.068 0.006 0.2275" rpy="0 0 0"/>
      <mass value="17.4"/>
      <inertia ixx="0.13" ixy="0" ixz="0" iyy="0.524" iyz="0" izz="0.539"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.0 0.07 0.16415" rpy="-1.5707963267948966 0 0"/>
      <mass value="4.8"/>
      <inertia ixx="0.066" ixy="0" ixz="0" iyy="0.086" iyz="0" izz="0.0125"/>
    </inertial>
  </link>
  <link name="link4">
    <inertial>
      <origin xyz="0.0 0.0 0.4508" rpy="1.5707963267948966 0 0"/>
      <mass value="0.82"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.0013" iyz="0" izz="0.0018"/>
    </inertial>
  </link>
  <link name="link5">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <link name="link6">
    <inertial>
      <origin xyz="0.0 0.0 0.032" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="4e-05"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.792526803191" upper="2.792526803191" velocity="2.0" effort="97.6"/>
    <lvictl:limits acceleration="10.0"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.0 0 0.67183" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398163397" upper="3.926990816987" velocity="2.0" effort="186.4"/>
    <lvictl:limits acceleration="10.0"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4318 0 0.0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.926990816987" upper="0.785398163397" velocity="2.0" effort="89.4"/>
    <lvictl:limits acceleration="10.0"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0203 0 0.15005" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.919862177194" upper="2.96705972839" velocity="3.0" effort="24.2"/>
    <lvictl:limits acceleration="20.0"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.0 0 0.4318" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.745329251994" upper="1.745329251994" velocity="3.0" effort="20.1"/>
    <lvictl:limits acceleration="20.0"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.0 0 0.0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.642575810305" upper="4.642575810305" velocity="3.0" effort="21.3"/>
    <lvictl:limits acceleration="20.0"/>
  </joint>
  <!-- DH frame 6 coincides with link6 (d6 = a6 = alpha6 = 0): its origin is the wrist centre. -->
  <link name="wrist_center"/>
  <joint name="wrist_center_joint" type="fixed">
    <parent link="link6"/>
    <child link="wrist_center"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- A tool point 0.1 m along the flange z axis: all six joints become kinematically redundant. -->
  <link name="tool0"/>
  <joint name="tool0_joint" type="fixed">
    <parent link="link6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
  <transmission name="joint1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor1">
      <mechanicalReduction>-62.6111</mechanicalReduction>
      <drake:rotor_inertia value="0.0002"/>
      <drake:gear_ratio value="-62.6111"/>
      <lvictl:viscous_friction value="0.00148"/>
      <lvictl:coulomb_friction positive="0.395" negative="-0.435"/>
    </actuator>
  </transmission>
  <transmission name="joint2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint2"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor2">
      <mechanicalReduction>107.815</mechanicalReduction>
      <drake:rotor_inertia value="0.0002"/>
      <drake:gear_ratio value="107.815"/>
      <lvictl:viscous_friction value="0.000817"/>
      <lvictl:coulomb_friction positive="0.126" negative="-0.071"/>
    </actuator>
  </transmission>
  <transmission name="joint3_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint3"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor3">
      <mechanicalReduction>-53.7063</mechanicalReduction>
      <drake:rotor_inertia value="0.0002"/>
      <drake:gear_ratio value="-53.7063"/>
      <lvictl:viscous_friction value="0.00138"/>
      <lvictl:coulomb_friction positive="0.132" negative="-0.105"/>
    </actuator>
  </transmission>
  <transmission name="joint4_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint4"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor4">
      <mechanicalReduction>76.0364</mechanicalReduction>
      <drake:rotor_inertia value="3.3e-05"/>
      <drake:gear_ratio value="76.0364"/>
      <lvictl:viscous_friction value="7.12e-05"/>
      <lvictl:coulomb_friction positive="0.0112" negative="-0.0169"/>
    </actuator>
  </transmission>
  <transmission name="joint5_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint5"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor5">
      <mechanicalReduction>71.923</mechanicalReduction>
      <drake:rotor_inertia value="3.3e-05"/>
      <drake:gear_ratio value="71.923"/>
      <lvictl:viscous_friction value="8.26e-05"/>
      <lvictl:coulomb_friction positive="0.00926" negative="-0.0145"/>
    </actuator>
  </transmission>
  <transmission name="joint6_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint6"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor6">
      <mechanicalReduction>76.686</mechanicalReduction>
      <drake:rotor_inertia value="3.3e-05"/>
      <drake:gear_ratio value="76.686"/>
      <lvictl:viscous_friction value="3.67e-05"/>
      <lvictl:coulomb_friction positive="0.00396" negative="-0.0105"/>
    </actuator>
  </transmission>
</robot>
