<?xml version="1.0"?>
<!-- A sideboard written by hand, as a user would: a carcass (the root link), a
     drawer on top that slides out along +x, and a door below it hinged at its
     +y edge. Frame: x out of the front, z up, origin on the floor below the
     middle of the front. 0.5 m wide, 0.4 m deep, 0.7 m high. -->
<robot name="sideboard">
  <link name="carcass">
    <inertial>
      <origin xyz="-0.2 0 0.35"/>
      <mass value="15.0"/>
      <inertia ixx="0.9" ixy="0" ixz="0" iyy="0.8" iyz="0" izz="0.5"/>
    </inertial>
    <visual><origin xyz="-0.2 0.24 0.35"/><geometry><box size="0.4 0.02 0.7"/></geometry></visual>
    <visual><origin xyz="-0.2 -0.24 0.35"/><geometry><box size="0.4 0.02 0.7"/></geometry></visual>
    <visual><origin xyz="-0.2 0 0.69"/><geometry><box size="0.4 0.46 0.02"/></geometry></visual>
    <visual><origin xyz="-0.2 0 0.01"/><geometry><box size="0.4 0.46 0.02"/></geometry></visual>
    <visual><origin xyz="-0.39 0 0.35"/><geometry><box size="0.02 0.46 0.66"/></geometry></visual>
  </link>

  <link name="drawer">
    <inertial>
      <origin xyz="-0.17 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.07"/>
    </inertial>
    <visual><origin xyz="0.01 0 0"/><geometry><box size="0.02 0.45 0.14"/></geometry></visual>
    <visual><origin xyz="-0.18 0 -0.06"/><geometry><box size="0.34 0.42 0.01"/></geometry></visual>
  </link>
  <link name="drawer_knob">
    <inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
    <visual><geometry><box size="0.03 0.12 0.02"/></geometry></visual>
  </link>
  <joint name="drawer_slide" type="prismatic">
    <parent link="carcass"/>
    <child link="drawer"/>
    <origin xyz="0 0 0.6"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.3" effort="100" velocity="1"/>
    <dynamics damping="2.0" friction="3.0"/>
  </joint>
  <joint name="drawer_knob_mount" type="fixed">
    <parent link="drawer"/>
    <child link="drawer_knob"/>
    <origin xyz="0.04 0 0"/>
  </joint>

  <link name="door">
    <inertial>
      <origin xyz="0.01 -0.22 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
    <visual><origin xyz="0.01 -0.22 0"/><geometry><box size="0.02 0.44 0.44"/></geometry></visual>
  </link>
  <link name="door_knob">
    <inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
    <visual><geometry><box size="0.03 0.02 0.12"/></geometry></visual>
  </link>
  <joint name="door_hinge" type="revolute">
    <parent link="carcass"/>
    <child link="door"/>
    <origin xyz="0 0.22 0.28"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1.9" effort="50" velocity="1"/>
    <dynamics damping="0.3" friction="0.3"/>
  </joint>
  <joint name="door_knob_mount" type="fixed">
    <parent link="door"/>
    <child link="door_knob"/>
    <origin xyz="0.04 -0.4 0"/>
  </joint>
</robot>
