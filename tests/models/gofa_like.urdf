<?xml version="1.0"?>
<robot name="gofa_like">
  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>
  <link name="link5"/>
  <link name="link6"/>
  <link name="tool0"/>
  <joint name="joint1" type="revolute"><parent link="base_link"/><child link="link1"/><origin xyz="0 0 0.265" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/></joint>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0 0 0" rpy="-1.570796326794897 0 0"/><axis xyz="0 0 1"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/></joint>
  <joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0.444 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.926990816987241" upper="3.926990816987241" effort="10" velocity="1"/></joint>
  <joint name="joint4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="0.11 0.47 0" rpy="-1.570796326794897 0 0"/><axis xyz="0 0 1"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/></joint>
  <joint name="joint5" type="revolute"><parent link="link4"/><child link="link5"/><origin xyz="0 0 0" rpy="1.570796326794897 0 0"/><axis xyz="0 0 1"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/></joint>
  <joint name="joint6" type="revolute"><parent link="link5"/><child link="link6"/><origin xyz="0.08 0.101 0" rpy="-1.570796326794897 0 0"/><axis xyz="0 0 1"/><limit lower="-4.71238898038469" upper="4.71238898038469" effort="10" velocity="1"/></joint>
  <joint name="tool0_joint" type="fixed"><parent link="link6"/><child link="tool0"/><origin xyz="0 0 0.02" rpy="0 0 0"/></joint>
</robot>
