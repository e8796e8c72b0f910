<?xml version="1.0"?>
<!--
  A small 6R arm whose joint frames are deliberately awkward, for offsetik's tests:
  a "world" root with a rotated, offset base; rpy on every joint origin; axes that are
  not z (one is "0 -1 0", one is oblique); a fixed link between joints 3 and 4; a tool
  offset with rpy; and two prismatic fingers on the last link, the second a mimic of the
  first.  Geometry is irrelevant (no visuals): only the kinematics matter.
-->
<robot name="odd_frames">
  <link name="world"/>
  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link3_extension"/>
  <link name="link4"/>
  <link name="link5"/>
  <link name="link6"/>
  <link name="tool0"/>
  <link name="finger_left"/>
  <link name="finger_right"/>

  <joint name="world_to_base" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.3 -0.2 0.5" rpy="0.1 -0.2 0.7"/>
  </joint>
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="10" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.05 0.02 0.2" rpy="1.2 0.1 -0.4"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="1"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4 0 0.03" rpy="0 0.5 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="1"/>
  </joint>
  <joint name="link3_fixed" type="fixed">
    <parent link="link3"/>
    <child link="link3_extension"/>
    <origin xyz="0.1 0.01 0" rpy="0.2 0 0.1"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="link3_extension"/>
    <child link="link4"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="1"/>
  </joint>
  <joint name="j5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0.08 0.1" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="1"/>
  </joint>
  <joint name="j6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.09" rpy="0.3 0.2 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="10" velocity="1"/>
  </joint>
  <joint name="tool0_joint" type="fixed">
    <parent link="link6"/>
    <child link="tool0"/>
    <origin xyz="0.01 0.02 0.15" rpy="0.5 -0.3 1.1"/>
  </joint>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="link6"/>
    <child link="finger_left"/>
    <origin xyz="0 0.03 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
  </joint>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="link6"/>
    <child link="finger_right"/>
    <origin xyz="0 -0.03 0.1" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
    <mimic joint="finger_left_joint" multiplier="1" offset="0"/>
  </joint>
</robot>
