<?xml version="1.0"?>
<!-- A test object for tests/objects.rs, with numbers easy to combine by hand:
     a drawer on `slide` carrying a knob (fixed joint, turned 90 degrees about z) and
     a flap on `flap_joint`, whose limits [0.2, 1.0] exclude 0 so that it is held at
     0.2 rad; a door on `door_joint` that opens towards negative angles; a wheel on a
     continuous joint. -->
<robot name="test_object">
  <link name="frame"/>
  <link name="drawer">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/>
    </inertial>
    <visual>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.4 0.2"/></geometry>
    </visual>
  </link>
  <link name="knob">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0025"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.02"/></geometry>
    </visual>
  </link>
  <link name="flap">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="door">
    <inertial>
      <origin xyz="0 0.2 0" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.04"/>
    </inertial>
    <visual>
      <origin xyz="0 0.2 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.4 0.6"/></geometry>
    </visual>
  </link>
  <link name="wheel">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.1" length="0.02"/></geometry>
    </visual>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="frame"/>
    <child link="drawer"/>
    <origin xyz="0.5 0 0.4" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.3" effort="10" velocity="1"/>
    <dynamics damping="3" friction="1.5"/>
  </joint>
  <joint name="knob_joint" type="fixed">
    <parent link="drawer"/>
    <child link="knob"/>
    <origin xyz="0.2 0 0.1" rpy="0 0 1.5707963267948966"/>
  </joint>
  <joint name="flap_joint" type="revolute">
    <parent link="drawer"/>
    <child link="flap"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.2" upper="1.0" effort="10" velocity="1"/>
  </joint>
  <joint name="door_joint" type="revolute">
    <parent link="frame"/>
    <child link="door"/>
    <origin xyz="0.5 -0.3 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="0" effort="10" velocity="1"/>
  </joint>
  <joint name="wheel_joint" type="continuous">
    <parent link="frame"/>
    <child link="wheel"/>
    <origin xyz="0.5 0.5 0.4" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
  </joint>
</robot>
