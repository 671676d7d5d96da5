<?xml version="1.0"?>
<!-- An object whose lid is drawn with a mesh. -->
<robot name="mesh_lid">
  <link name="box"/>
  <link name="lid">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <geometry><mesh filename="lid.stl"/></geometry>
    </visual>
  </link>
  <joint name="lid_joint" type="revolute">
    <parent link="box"/>
    <child link="lid"/>
    <origin xyz="0.5 0 0.6" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="1.5" effort="10" velocity="1"/>
  </joint>
</robot>
