<?xml version="1.0"?>
<robot name="srs7">
  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>
  <link name="link5"/>
  <link name="link6"/>
  <link name="link7"/>
  <link name="tool0"/>
  <joint name="joint1" type="revolute"><parent link="base_link"/><child link="link1"/><origin xyz="0 0 0.36" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.96705972839036" upper="2.96705972839036" effort="10" velocity="1"/></joint>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0 0 0" rpy="-1.570796326794897 0 0"/><axis xyz="0 0 1"/><limit lower="-2.094395102393195" upper="2.094395102393195" effort="10" velocity="1"/></joint>
  <joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0 -0.42 0" rpy="1.570796326794897 0 0"/><axis xyz="0 0 1"/><limit lower="-2.96705972839036" upper="2.96705972839036" effort="10" velocity="1"/></joint>
  <joint name="joint4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="0 0 0" rpy="1.570796326794897 0 0"/><axis xyz="0 0 1"/><limit lower="-2.094395102393195" upper="2.094395102393195" effort="10" velocity="1"/></joint>
  <joint name="joint5" type="revolute"><parent link="link4"/><child link="link5"/><origin xyz="0 0.4 0" rpy="-1.570796326794897 0 0"/><axis xyz="0 0 1"/><limit lower="-2.96705972839036" upper="2.96705972839036" effort="10" velocity="1"/></joint>
  <joint name="joint6" type="revolute"><parent link="link5"/><child link="link6"/><origin xyz="0 0 0" rpy="-1.570796326794897 0 0"/><axis xyz="0 0 1"/><limit lower="-2.094395102393195" upper="2.094395102393195" effort="10" velocity="1"/></joint>
  <joint name="joint7" type="revolute"><parent link="link6"/><child link="link7"/><origin xyz="0 0 0" rpy="1.570796326794897 0 0"/><axis xyz="0 0 1"/><limit lower="-3.054326190990077" upper="3.054326190990077" effort="10" velocity="1"/></joint>
  <joint name="tool0_joint" type="fixed"><parent link="link7"/><child link="tool0"/><origin xyz="0 0 0.126" rpy="0 0 0"/></joint>
</robot>
