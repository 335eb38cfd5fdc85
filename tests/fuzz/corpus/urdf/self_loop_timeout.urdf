<?xml version="1.0"?>
<robot name="two" xmlns:lvictl="https://github.com/lvictl/lvictl">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.5 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="X0.1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="2" effort="50"/><lvictl:limits acceleration="10"/></joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l1"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>
    <limit velocity="2" effort="20"/></joint>
</robot>
