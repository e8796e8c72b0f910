<?xml version="1.0"?>
<robot name="hsr_rounded">
  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>
  <link name="link5"/>
  <link name="link6"/>
  <link name="tool0"/>
  <joint name="joint1" type="revolute"><parent link="base_link"/><child link="link1"/><origin xyz="-5.7710568012e-05 7.11174e-10 -9.6698148927e-05" rpy="7.354580048e-06 0 0"/><axis xyz="0 0 1"/><limit lower="-2.705260340591211" upper="2.705260340591211" effort="10" velocity="1"/></joint>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="-7.7470578138e-05 -0.096092436205738 1.77861411e-07" rpy="1.570794475854092 0 0"/><axis xyz="0 0 1"/><limit lower="0.034906585039887" upper="3.106686068549906" effort="10" velocity="1"/></joint>
  <joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0.725984026853567 -2.027130856e-06 0.126460015250736" rpy="1.6029816633e-05 0 0"/><axis xyz="0 0 1"/><limit lower="-3.81354441560761" upper="0.671951762017817" effort="10" velocity="1"/></joint>
  <joint name="joint4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="8.9322847794e-05 -0.630459052555191 -8.387586642e-06" rpy="1.57080963073051 0 0"/><axis xyz="0 0 1"/><limit lower="-1.570796326794897" upper="1.570796326794897" effort="10" velocity="1"/></joint>
  <joint name="joint5" type="revolute"><parent link="link4"/><child link="link5"/><origin xyz="7.2080895782e-05 0.091077829649696 8.91363733e-07" rpy="-1.570786539959433 0 0"/><axis xyz="0 0 1"/><limit lower="-1.684242728174528" upper="1.684242728174528" effort="10" velocity="1"/></joint>
  <joint name="joint6" type="revolute"><parent link="link5"/><child link="link6"/><origin xyz="-9.5157388299e-05 -0.121954760391334 -1.222633074e-06" rpy="1.570806352095018 0 0"/><axis xyz="0 0 1"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/></joint>
  <joint name="tool0_joint" type="fixed"><parent link="link6"/><child link="tool0"/><origin xyz="2.1716953334e-05 7.619548335e-06 -7.459781477e-06" rpy="-2.497047374e-06 2.246738105e-06 -1.1348438205e-05"/></joint>
</robot>
