<?xml version="1.0"?>
<!-- Two trees: the lid's box and a loose shelf that no joint attaches. -->
<robot name="two_roots">
  <link name="box"/>
  <link name="shelf"/>
  <link name="lid">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="lid_joint" type="revolute">
    <parent link="box"/>
    <child link="lid"/>
    <origin xyz="0.5 0 0.6" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="1.5" effort="10" velocity="1"/>
  </joint>
</robot>
