<?xml version="1.0"?>
<!-- An object whose moving part (lid and knob) has no <inertial>. -->
<robot name="massless_lid">
  <link name="box">
    <inertial>
      <mass value="5"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="lid"/>
  <link name="lid_knob"/>
  <joint name="lid_joint" type="revolute">
    <parent link="box"/>
    <child link="lid"/>
    <origin xyz="0.5 0 0.6" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="1.5" effort="10" velocity="1"/>
  </joint>
  <joint name="lid_knob_joint" type="fixed">
    <parent link="lid"/>
    <child link="lid_knob"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
</robot>
