<?xml version="1.0"?>
<robot name="random_dh">
  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>
  <link name="link5"/>
  <link name="link6"/>
  <link name="tool0"/>
  <joint name="joint1" type="revolute"><parent link="base_link"/><child link="link1"/><origin xyz="0.030531481177555 -0.087268084721111 -0.057931420781658" rpy="-0.984758167995869 0 0"/><axis xyz="0 0 1"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/></joint>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="-0.100402587529694 -0.008369344390786 -0.105874737029453" rpy="3.062707200397904 0 0"/><axis xyz="0 0 1"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/></joint>
  <joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0.139459144403595 0.126146357140205 0.069311831972935" rpy="-1.068371118805674 0 0"/><axis xyz="0 0 1"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/></joint>
  <joint name="joint4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="-0.301622100090248 0.089461803695641 -0.265485089002309" rpy="-2.816568303237653 0 0"/><axis xyz="0 0 1"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/></joint>
  <joint name="joint5" type="revolute"><parent link="link4"/><child link="link5"/><origin xyz="-0.392883355571652 -0.034796254207918 -0.259277934243893" rpy="3.008185312276845 0 0"/><axis xyz="0 0 1"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/></joint>
  <joint name="joint6" type="revolute"><parent link="link5"/><child link="link6"/><origin xyz="0.228168767461097 -0.06963938498371 0.223448197915981" rpy="-2.839475194537433 0 0"/><axis xyz="0 0 1"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/></joint>
  <joint name="tool0_joint" type="fixed"><parent link="link6"/><child link="tool0"/><origin xyz="-0.062732736264434 -0.000546417451705 0.051893315364467" rpy="1.494783787671372 -0.832565420169845 0.861288734466532"/></joint>
</robot>
