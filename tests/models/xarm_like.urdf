<?xml version="1.0"?>
<robot name="xarm_like">
  <link name="base_link"/>
  <link name="link1"/>
  <joint name="joint1" type="revolute"><parent link="base_link"/><child link="link1"/><origin xyz="0 0 0.267" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-6.2832" upper="6.2832" effort="50" velocity="3.14"/></joint>
  <link name="link2"/>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0 0 0" rpy="-1.5708 0 0"/><axis xyz="0 0 1"/><limit lower="-2.059" upper="2.0944" effort="50" velocity="3.14"/></joint>
  <link name="link3"/>
  <joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0.0535 -0.2845 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.927" upper="0.192" effort="50" velocity="3.14"/></joint>
  <link name="link4"/>
  <joint name="joint4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="0.0775 0.3425 0" rpy="-1.5708 0 0"/><axis xyz="0 0 1"/><limit lower="-6.2832" upper="6.2832" effort="50" velocity="3.14"/></joint>
  <link name="link5"/>
  <joint name="joint5" type="revolute"><parent link="link4"/><child link="link5"/><origin xyz="0 0 0" rpy="1.5708 0 0"/><axis xyz="0 0 1"/><limit lower="-1.693" upper="3.1416" effort="50" velocity="3.14"/></joint>
  <link name="link6"/>
  <joint name="joint6" type="revolute"><parent link="link5"/><child link="link6"/><origin xyz="0.076 0.097 0" rpy="-1.5708 0 0"/><axis xyz="0 0 1"/><limit lower="-6.2832" upper="6.2832" effort="50" velocity="3.14"/></joint>
  <link name="tool0"/>
  <joint name="tool0_joint" type="fixed"><parent link="link6"/><child link="tool0"/><origin xyz="0 0 0.02" rpy="0 0 0"/></joint>
</robot>
