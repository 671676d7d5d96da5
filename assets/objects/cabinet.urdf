<?xml version="1.0"?>
<!--
  A kitchen base cabinet for mechlab, in the style of the PartNet-Mobility / SAPIEN
  articulated objects: a carcass (the root link "base") with two drawers in its left
  column and a door in its right column, all of simple boxes.

  Frame: x out of the front, z up, the origin at the floor below the middle of the
  front. The carcass is 0.45 m deep, 0.8 m wide and 0.8 m high; its panels are
  18 mm board, the fronts 20 mm. Masses and inertias are those of the boxes drawn,
  at 450 kg/m^3 (light particle board), each handle 0.15 kg; every inertial is the
  combination of its link's boxes about their common centre of mass (to 5 digits).

  Joint value 0 is closed. The drawers slide out along +x up to 0.35 m; the door
  turns about a vertical hinge at its outer edge and opens towards negative angles
  (its limit is [-1.75, 0] rad), as in many PartNet-Mobility doors; mechlab flips
  such a joint so that opening counts positive. <dynamics>: the drawers' runners
  2 N of dry friction and 2 N s/m of damping, the door's hinge 0.5 N m and
  0.5 N m s/rad. Every <visual> box has a <collision> box of the same size and place.
-->
<robot name="cabinet">
  <material name="white"><color rgba="0.9 0.9 0.88 1"/></material>
  <material name="oak"><color rgba="0.76 0.6 0.42 1"/></material>
  <material name="steel"><color rgba="0.55 0.56 0.6 1"/></material>
  <link name="base">
    <inertial>
      <origin xyz="-0.274007 0.0132739 0.4" rpy="0 0 0"/>
      <mass value="20.11"/>
      <inertia ixx="2.9816" ixy="-0.015483" ixz="0" iyy="1.9497" iyz="0" izz="1.8859"/>
    </inertial>
    <visual>
      <origin xyz="-0.225 0.391 0.4" rpy="0 0 0"/>
      <geometry><box size="0.45 0.018 0.8"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="-0.225 0.391 0.4" rpy="0 0 0"/>
      <geometry><box size="0.45 0.018 0.8"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.225 -0.391 0.4" rpy="0 0 0"/>
      <geometry><box size="0.45 0.018 0.8"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="-0.225 -0.391 0.4" rpy="0 0 0"/>
      <geometry><box size="0.45 0.018 0.8"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.225 0 0.791" rpy="0 0 0"/>
      <geometry><box size="0.45 0.764 0.018"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="-0.225 0 0.791" rpy="0 0 0"/>
      <geometry><box size="0.45 0.764 0.018"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.225 0 0.009" rpy="0 0 0"/>
      <geometry><box size="0.45 0.764 0.018"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="-0.225 0 0.009" rpy="0 0 0"/>
      <geometry><box size="0.45 0.764 0.018"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.441 0 0.4" rpy="0 0 0"/>
      <geometry><box size="0.018 0.764 0.764"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="-0.441 0 0.4" rpy="0 0 0"/>
      <geometry><box size="0.018 0.764 0.764"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.216 0 0.4" rpy="0 0 0"/>
      <geometry><box size="0.432 0.018 0.764"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="-0.216 0 0.4" rpy="0 0 0"/>
      <geometry><box size="0.432 0.018 0.764"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.216 0.2045 0.4" rpy="0 0 0"/>
      <geometry><box size="0.432 0.373 0.018"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="-0.216 0.2045 0.4" rpy="0 0 0"/>
      <geometry><box size="0.432 0.373 0.018"/></geometry>
    </collision>
  </link>
  <link name="drawer_top">
    <inertial>
      <origin xyz="-0.154688 0 -0.0434411" rpy="0 0 0"/>
      <mass value="3.565"/>
      <inertia ixx="0.094533" ixy="0" ixz="-0.011222" iyy="0.127" iyz="0" izz="0.15415"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.39 0.37"/></geometry>
      <material name="oak"/>
    </visual>
    <collision>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.39 0.37"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.21 0.175 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.4 0.012 0.25"/></geometry>
      <material name="oak"/>
    </visual>
    <collision>
      <origin xyz="-0.21 0.175 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.4 0.012 0.25"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.21 -0.175 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.4 0.012 0.25"/></geometry>
      <material name="oak"/>
    </visual>
    <collision>
      <origin xyz="-0.21 -0.175 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.4 0.012 0.25"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.21 0 -0.149" rpy="0 0 0"/>
      <geometry><box size="0.4 0.338 0.012"/></geometry>
      <material name="oak"/>
    </visual>
    <collision>
      <origin xyz="-0.21 0 -0.149" rpy="0 0 0"/>
      <geometry><box size="0.4 0.338 0.012"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.404 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.012 0.338 0.25"/></geometry>
      <material name="oak"/>
    </visual>
    <collision>
      <origin xyz="-0.404 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.012 0.338 0.25"/></geometry>
    </collision>
  </link>
  <link name="drawer_top_handle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00025" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="0.00025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.14 0.02"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.14 0.02"/></geometry>
    </collision>
  </link>
  <link name="drawer_bottom">
    <inertial>
      <origin xyz="-0.154688 0 -0.0434411" rpy="0 0 0"/>
      <mass value="3.565"/>
      <inertia ixx="0.094533" ixy="0" ixz="-0.011222" iyy="0.127" iyz="0" izz="0.15415"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.39 0.37"/></geometry>
      <material name="oak"/>
    </visual>
    <collision>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.39 0.37"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.21 0.175 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.4 0.012 0.25"/></geometry>
      <material name="oak"/>
    </visual>
    <collision>
      <origin xyz="-0.21 0.175 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.4 0.012 0.25"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.21 -0.175 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.4 0.012 0.25"/></geometry>
      <material name="oak"/>
    </visual>
    <collision>
      <origin xyz="-0.21 -0.175 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.4 0.012 0.25"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.21 0 -0.149" rpy="0 0 0"/>
      <geometry><box size="0.4 0.338 0.012"/></geometry>
      <material name="oak"/>
    </visual>
    <collision>
      <origin xyz="-0.21 0 -0.149" rpy="0 0 0"/>
      <geometry><box size="0.4 0.338 0.012"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.404 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.012 0.338 0.25"/></geometry>
      <material name="oak"/>
    </visual>
    <collision>
      <origin xyz="-0.404 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.012 0.338 0.25"/></geometry>
    </collision>
  </link>
  <link name="drawer_bottom_handle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00025" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="0.00025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.14 0.02"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.14 0.02"/></geometry>
    </collision>
  </link>
  <link name="door">
    <inertial>
      <origin xyz="0.01 0.1975 0" rpy="0 0 0"/>
      <mass value="2.702"/>
      <inertia ixx="0.16518" ixy="0" ixz="0" iyy="0.13014" iyz="0" izz="0.035219"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0.1975 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.395 0.76"/></geometry>
      <material name="oak"/>
    </visual>
    <collision>
      <origin xyz="0.01 0.1975 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.395 0.76"/></geometry>
    </collision>
  </link>
  <link name="door_handle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.000325" ixy="0" ixz="0" iyy="0.000325" iyz="0" izz="1e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.16"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.16"/></geometry>
    </collision>
  </link>

  <joint name="drawer_top_joint" type="prismatic">
    <parent link="base"/>
    <child link="drawer_top"/>
    <origin xyz="0 0.2 0.595" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.35" effort="100" velocity="1"/>
    <dynamics damping="2" friction="2"/>
  </joint>
  <joint name="drawer_top_handle_joint" type="fixed">
    <parent link="drawer_top"/>
    <child link="drawer_top_handle"/>
    <origin xyz="0.045 0 0.12" rpy="0 0 0"/>
  </joint>
  <joint name="drawer_bottom_joint" type="prismatic">
    <parent link="base"/>
    <child link="drawer_bottom"/>
    <origin xyz="0 0.2 0.205" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.35" effort="100" velocity="1"/>
    <dynamics damping="2" friction="2"/>
  </joint>
  <joint name="drawer_bottom_handle_joint" type="fixed">
    <parent link="drawer_bottom"/>
    <child link="drawer_bottom_handle"/>
    <origin xyz="0.045 0 0.12" rpy="0 0 0"/>
  </joint>
  <joint name="door_joint" type="revolute">
    <parent link="base"/>
    <child link="door"/>
    <origin xyz="0 -0.4 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.75" upper="0" effort="100" velocity="1"/>
    <dynamics damping="0.5" friction="0.5"/>
  </joint>
  <joint name="door_handle_joint" type="fixed">
    <parent link="door"/>
    <child link="door_handle"/>
    <origin xyz="0.045 0.35 0.05" rpy="0 0 0"/>
  </joint>
</robot>
