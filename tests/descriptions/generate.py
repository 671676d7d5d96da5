#!/usr/bin/env python3
"""Writes the test robot descriptions and meshes in this folder (committed, so
tests need no Python). Run from anywhere: python3 tests/descriptions/generate.py

Every arm has the kinematics, limits and masses of the bundled LWR 4+
(assets/lwr4/lwr4.urdf); they differ in their shapes (meshes), joint types,
joint count or side branches.
"""

import math
import struct
from pathlib import Path

HERE = Path(__file__).resolve().parent
INVALID = HERE.parent / "invalid" / "urdf"
MESHES = HERE / "packages" / "mechlab_test_meshes" / "meshes"

# (name, parent origin z, axis, lower/upper, velocity, effort)
JOINTS = [
    ("lwr_a1", 0.11, "0 0 1", 2.967060, 1.919862, 176),
    ("lwr_a2", 0.2005, "0 1 0", 2.094395, 1.919862, 176),
    ("lwr_e1", 0.2, "0 0 1", 2.967060, 2.234021, 100),
    ("lwr_a3", 0.2, "0 -1 0", 2.094395, 2.234021, 100),
    ("lwr_a4", 0.2, "0 0 1", 2.967060, 3.560472, 100),
    ("lwr_a5", 0.19, "0 1 0", 2.094395, 3.211406, 38),
    ("lwr_a6", 0.078, "0 0 1", 2.967060, 3.211406, 38),
]
# (com xyz, mass, ixx=iyy, izz, shape centre z, radius, length)
LINKS = [
    ("0 0.01 0.10025", 2.7, 0.011897, 0.005704, 0.10025, 0.065, 0.2005),
    ("0 -0.01 0.1", 2.7, 0.011852, 0.005704, 0.1, 0.065, 0.2),
    ("0 0.01 0.1", 2.5, 0.010974, 0.005281, 0.1, 0.065, 0.2),
    ("0 -0.01 0.1", 2.5, 0.010974, 0.005281, 0.1, 0.065, 0.2),
    ("0 0.01 0.095", 1.7, 0.006644, 0.003060, 0.095, 0.06, 0.19),
    ("0 0 0.039", 1, 0.001263, 0.001512, 0.039, 0.055, 0.078),
    ("0 0 0.03", 0.3, 0.000480, 0.000240, 0.03, 0.04, 0.06),
]
PACKAGE = "package://mechlab_test_meshes/meshes"


def cylinder(z, radius, length, material):
    geometry = f'<cylinder radius="{radius}" length="{length}"/>'
    return shapes(z, geometry, geometry, material)


def shapes(z, visual, collision, material):
    return (
        f'    <visual>\n      <origin xyz="0 0 {z}" rpy="0 0 0"/>\n'
        f"      <geometry>{visual}</geometry>\n      <material name=\"{material}\"/>\n    </visual>\n"
        f'    <collision>\n      <origin xyz="0 0 {z}" rpy="0 0 0"/>\n'
        f"      <geometry>{collision}</geometry>\n    </collision>\n"
    )


def mesh(file, scale):
    return f'<mesh filename="{file}" scale="{scale[0]} {scale[1]} {scale[2]}"/>'


def link_shapes(i, with_meshes):
    """Shapes of link i (0 = base, 1..7)."""
    material = "orange" if i % 2 else "grey"
    if i == 0:
        if with_meshes:
            m = mesh(f"{PACKAGE}/box.dae", (0.16, 0.16, 0.11))
            return shapes(0.055, m, m, "grey")
        return cylinder(0.055, 0.08, 0.11, "grey")
    _, _, _, _, z, radius, length = LINKS[i - 1]
    if not with_meshes:
        return cylinder(z, radius, length, material)
    if i == 6:
        m = mesh(f"{PACKAGE}/cube.stl", (2 * radius, 2 * radius, length))
    elif i == 7:
        m = mesh(f"{PACKAGE}/box.dae", (2 * radius, 2 * radius, length))
    else:
        m = mesh(f"{PACKAGE}/prism.obj", (radius, radius, length))
    return shapes(z, m, m, material)


def arm(name, joint_types=None, with_meshes=False, extra="", tcp_parent="lwr_link_7", extra_joints=()):
    """An LWR-like arm; joint_types overrides the type of each of the 7 joints."""
    joint_types = joint_types or ["revolute"] * 7
    out = [
        '<?xml version="1.0"?>',
        f"<!-- Written by tests/descriptions/generate.py: {name}. -->",
        f'<robot name="{name}">',
        '  <material name="orange"><color rgba="1.0 0.45 0.0 1"/></material>',
        '  <material name="grey"><color rgba="0.45 0.45 0.5 1"/></material>',
        '  <link name="lwr_base">',
        link_shapes(0, with_meshes).rstrip("\n"),
        "  </link>",
    ]
    for i, (com, mass, ixx, izz, *_rest) in enumerate(LINKS, start=1):
        out += [
            f'  <link name="lwr_link_{i}">',
            f'    <inertial>\n      <origin xyz="{com}" rpy="0 0 0"/>\n      <mass value="{mass}"/>',
            f'      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{ixx}" iyz="0" izz="{izz}"/>\n    </inertial>',
            link_shapes(i, with_meshes).rstrip("\n"),
            "  </link>",
        ]
    out.append('  <link name="tcp"/>')
    parent = "lwr_base"
    for i, ((jname, z, axis, limit, velocity, effort), kind) in enumerate(zip(JOINTS, joint_types), start=1):
        child = f"lwr_link_{i}"
        if kind == "fixed":
            limit_xml = ""
        elif kind == "continuous":
            limit_xml = f'\n    <limit velocity="{velocity}" effort="{effort}"/>'
        elif kind == "no_effort":
            kind = "revolute"
            limit_xml = f'\n    <limit lower="{-limit}" upper="{limit}" velocity="{velocity}"/>'
        else:
            limit_xml = f'\n    <limit lower="{-limit:.6f}" upper="{limit:.6f}" velocity="{velocity}" effort="{effort}"/>'
        out.append(
            f'  <joint name="{jname}" type="{kind}">\n    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
            f'    <origin xyz="0 0 {z}" rpy="0 0 0"/>\n    <axis xyz="{axis}"/>{limit_xml}\n  </joint>'
        )
        parent = child
    out.extend(extra_joints)
    out.append(
        f'  <joint name="tcp_joint" type="fixed">\n    <parent link="{tcp_parent}"/>\n    <child link="tcp"/>\n'
        '    <origin xyz="0 0 0.12" rpy="0 0 0"/>\n  </joint>'
    )
    out.append(extra.rstrip("\n")) if extra else None
    out.append("</robot>")
    return "\n".join(out) + "\n"


def finger(name, lower, upper, axis, mimic=""):
    return f"""  <link name="{name}">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.000005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.015 0.01 0.04"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="{name}_joint" type="prismatic">
    <parent link="lwr_link_7"/>
    <child link="{name}"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="{axis}"/>
    <limit lower="{lower}" upper="{upper}" velocity="0.2" effort="20"/>{mimic}
  </joint>
"""


def inertia_xml(ixx, iyy, izz):
    return f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>'


def lwr_inertia(i):
    """The <inertia> of the LWR's link i (1..7) as arm() writes it."""
    _, _, ixx, izz, *_rest = LINKS[i - 1]
    return inertia_xml(ixx, ixx, izz)


def fixed_link(name, parent, xyz, inner=""):
    """A link holding `inner` (its <inertial>, shapes), fixed to `parent` at `xyz`."""
    return (
        f'  <link name="{name}">\n{inner}  </link>\n'
        f'  <joint name="{name}_joint" type="fixed">\n    <parent link="{parent}"/>\n    <child link="{name}"/>\n'
        f'    <origin xyz="{xyz}" rpy="0 0 0"/>\n  </joint>\n'
    )


def point_mass(mass):
    """The <inertial> of a point mass [kg] at the link's origin: no inertia of its own."""
    return f'    <inertial>\n      <mass value="{mass}"/>\n      {inertia_xml(0, 0, 0)}\n    </inertial>\n'


def lwr_chain(prefix, parent, origin):
    """The LWR's base, seven links and joints with names prefixed, its base fixed to
    `parent` at `origin` (xyz), and its tool link PREFIXtcp 0.12 m beyond link 7."""
    out = [fixed_link(f"{prefix}base", parent, origin, link_shapes(0, False))]
    chain_parent = f"{prefix}base"
    for i, ((jname, z, axis, limit, velocity, effort), link) in enumerate(zip(JOINTS, LINKS), start=1):
        com, mass, ixx, izz, *_rest = link
        child = f"{prefix}link_{i}"
        out.append(
            f'  <link name="{child}">\n    <inertial>\n      <origin xyz="{com}" rpy="0 0 0"/>\n'
            f'      <mass value="{mass}"/>\n      {inertia_xml(ixx, ixx, izz)}\n    </inertial>\n'
            f"{link_shapes(i, False)}  </link>\n"
        )
        out.append(
            f'  <joint name="{prefix}{jname[4:]}" type="revolute">\n    <parent link="{chain_parent}"/>\n'
            f'    <child link="{child}"/>\n    <origin xyz="0 0 {z}" rpy="0 0 0"/>\n    <axis xyz="{axis}"/>\n'
            f'    <limit lower="{-limit:.6f}" upper="{limit:.6f}" velocity="{velocity}" effort="{effort}"/>\n  </joint>\n'
        )
        chain_parent = child
    out.append(fixed_link(f"{prefix}tcp", chain_parent, "0 0 0.12"))
    return "".join(out)


def torso_arms():
    """A pedestal with a prismatic torso (0 to 0.4 m up), a head on a revolute joint,
    and two LWR arms: `left_` at the torso's origin, `right_` 0.6 m to its right."""
    box = '<box size="0.3 0.4 0.2"/>'
    return f"""<?xml version="1.0"?>
<!-- Written by tests/descriptions/generate.py: torso_arms. -->
<robot name="torso_arms">
  <material name="orange"><color rgba="1.0 0.45 0.0 1"/></material>
  <material name="grey"><color rgba="0.45 0.45 0.5 1"/></material>
  <link name="pedestal">
    <inertial>
      <mass value="30"/>
      {inertia_xml(1, 1, 1)}
    </inertial>
{shapes(-0.1, box, box, "grey")}  </link>
  <link name="torso">
    <inertial>
      <origin xyz="0 -0.3 -0.1" rpy="0 0 0"/>
      <mass value="10"/>
      {inertia_xml(0.2, 0.1, 0.2)}
    </inertial>
  </link>
  <joint name="torso_lift" type="prismatic">
    <parent link="pedestal"/>
    <child link="torso"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.4" velocity="0.1" effort="1000"/>
  </joint>
  <link name="head">
    <inertial>
      <mass value="2"/>
      {inertia_xml(0.01, 0.01, 0.01)}
    </inertial>
  </link>
  <joint name="head_pan" type="revolute">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="0 -0.3 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="10"/>
  </joint>
{lwr_chain("left_", "torso", "0 0 0")}{lwr_chain("right_", "torso", "0 -0.6 0")}</robot>
"""


def binary_stl(triangles):
    data = bytearray(b"mechlab test mesh".ljust(80, b" "))
    data += struct.pack("<I", len(triangles))
    for a, b, c in triangles:
        u = [b[i] - a[i] for i in range(3)]
        v = [c[i] - a[i] for i in range(3)]
        n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        length = math.sqrt(sum(x * x for x in n)) or 1.0
        data += struct.pack("<3f", *[x / length for x in n])
        for p in (a, b, c):
            data += struct.pack("<3f", *p)
        data += b"\0\0"
    return bytes(data)


def cube():
    """A unit cube centred on the origin: 8 corners, 12 outward-facing triangles."""
    corners = [(x - 0.5, y - 0.5, z - 0.5) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    triangles = []
    for a, b, c, d in faces:
        triangles += [(a, b, c), (a, c, d)]
    return corners, triangles


def prism_obj(sides=6):
    lines = ["# A prism of radius 1 and height 1 along z, centred on the origin.", "mtllib prism.mtl", "o prism"]
    for z in (-0.5, 0.5):
        for k in range(sides):
            angle = 2 * math.pi * k / sides
            lines.append(f"v {math.cos(angle):.6f} {math.sin(angle):.6f} {z}")
    lines.append("usemtl orange_matte")
    bottom = [k + 1 for k in range(sides)]
    top = [k + 1 + sides for k in range(sides)]
    lines.append("f " + " ".join(str(i) for i in reversed(bottom)))
    lines.append("f " + " ".join(str(i) for i in top))
    for k in range(sides):
        a, b = bottom[k], bottom[(k + 1) % sides]
        lines.append(f"f {a} {b} {top[(k + 1) % sides]} {top[k]}")
    return "\n".join(lines) + "\n"


def box_dae():
    corners, triangles = cube()
    positions = " ".join(f"{c:g}" for p in corners for c in p)
    indices = " ".join(str(i) for t in triangles for i in t)
    return f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>
    <unit name="meter" meter="1"/>
    <up_axis>Z_UP</up_axis>
  </asset>
  <library_effects>
    <effect id="blue-effect">
      <profile_COMMON>
        <technique sid="common">
          <lambert>
            <diffuse><color sid="diffuse">0.1 0.3 0.8 1</color></diffuse>
          </lambert>
        </technique>
      </profile_COMMON>
    </effect>
  </library_effects>
  <library_materials>
    <material id="blue-material" name="blue">
      <instance_effect url="#blue-effect"/>
    </material>
  </library_materials>
  <library_geometries>
    <geometry id="box-mesh" name="box">
      <mesh>
        <source id="box-positions">
          <float_array id="box-positions-array" count="{len(corners) * 3}">{positions}</float_array>
          <technique_common>
            <accessor source="#box-positions-array" count="{len(corners)}" stride="3">
              <param name="X" type="float"/>
              <param name="Y" type="float"/>
              <param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="box-vertices">
          <input semantic="POSITION" source="#box-positions"/>
        </vertices>
        <triangles material="blue-material" count="{len(triangles)}">
          <input semantic="VERTEX" source="#box-vertices" offset="0"/>
          <p>{indices}</p>
        </triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="Scene" name="Scene">
      <node id="box" name="box" type="NODE">
        <instance_geometry url="#box-mesh" name="box">
          <bind_material>
            <technique_common>
              <instance_material symbol="blue-material" target="#blue-material"/>
            </technique_common>
          </bind_material>
        </instance_geometry>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene>
    <instance_visual_scene url="#Scene"/>
  </scene>
</COLLADA>
"""


def write(path, content):
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = "wb" if isinstance(content, bytes) else "w"
    with open(path, mode) as f:
        f.write(content)


def main():
    corners, triangles = cube()
    write(MESHES / "cube.stl", binary_stl([tuple(corners[i] for i in t) for t in triangles]))
    write(MESHES / "prism.obj", prism_obj())
    write(MESHES / "prism.mtl", "newmtl orange_matte\nKd 0.9 0.5 0.1\n")
    write(MESHES / "box.dae", box_dae())

    urdf = HERE / "urdf"
    write(urdf / "mesh_arm.urdf", arm("mesh_arm", with_meshes=True))
    write(urdf / "continuous_arm.urdf", arm("continuous_arm", ["revolute"] * 6 + ["continuous"]))
    mimic = '\n    <mimic joint="finger_left_joint" multiplier="1.0" offset="0.015"/>'
    fingers = finger("finger_left", 0.0, 0.04, "0 1 0") + finger("finger_right", 0.0, 0.04, "0 -1 0", mimic)
    write(urdf / "finger_arm.urdf", arm("finger_arm", extra=fingers))
    six = ["revolute", "revolute", "fixed", "revolute", "revolute", "revolute", "revolute"]
    write(urdf / "six_joint_arm.urdf", arm("six_joint_arm", six))
    # A 0.2 kg point mass and a massless frame fixed to link 7; link 6 a point mass itself.
    extra = fixed_link("tool_mass", "lwr_link_7", "0 0.05 0.1", point_mass(0.2))
    extra += fixed_link("camera_frame", "lwr_link_7", "0.1 0 0")
    lumped = arm("lumped_arm", extra=extra).replace(lwr_inertia(6), inertia_xml(0, 0, 0))
    write(urdf / "lumped_arm.urdf", lumped)
    write(urdf / "torso_arms.urdf", torso_arms())

    # Invalid descriptions (tests/invalid).
    write(INVALID / "five_joints.urdf", arm("five_joints", ["revolute"] * 5 + ["fixed"] * 2))
    extra_link = """  <link name="lwr_link_8">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
"""
    eighth = """  <joint name="lwr_a7" type="revolute">
    <parent link="lwr_link_7"/>
    <child link="lwr_link_8"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" velocity="1" effort="10"/>
  </joint>"""
    write(
        INVALID / "eight_joints.urdf",
        arm("eight_joints", extra=extra_link, tcp_parent="lwr_link_8", extra_joints=[eighth]),
    )
    broken = arm("five_inertias")
    for i in range(1, 6):
        broken = broken.replace(lwr_inertia(i), inertia_xml(0.001, 0.001, 0.01), 1)
    write(INVALID / "five_inertias.urdf", broken)
    write(INVALID / "no_effort.urdf", arm("no_effort", ["revolute"] * 4 + ["no_effort"] + ["revolute"] * 2))
    stuck = finger("finger_left", 0.01, 0.04, "0 1 0")
    write(INVALID / "branch_unlockable.urdf", arm("branch_unlockable", extra=stuck))
    cycle = finger("finger_left", 0.0, 0.04, "0 1 0", '\n    <mimic joint="finger_right_joint"/>') + finger(
        "finger_right", 0.0, 0.04, "0 -1 0", '\n    <mimic joint="finger_left_joint"/>'
    )
    write(INVALID / "mimic_cycle.urdf", arm("mimic_cycle", extra=cycle))
    good = arm("meshes", with_meshes=True)
    write(INVALID / "mesh_missing.urdf", good.replace(f"{PACKAGE}/cube.stl", f"{PACKAGE}/no_such_mesh.stl"))
    write(
        INVALID / "mesh_unknown_package.urdf",
        good.replace(f"{PACKAGE}/cube.stl", "package://no_such_package/meshes/cube.stl"),
    )
    write(INVALID / "mesh_unreadable.urdf", good.replace(f"{PACKAGE}/cube.stl", "not_a_mesh.stl"))
    write(INVALID / "not_a_mesh.stl", b"solid broken\n  facet normal 0 0 one\n" + bytes(range(256)))
    plain = arm("duplicates")
    write(INVALID / "duplicate_link.urdf", plain.replace('<link name="lwr_link_6">', '<link name="lwr_link_5">', 1))
    write(INVALID / "duplicate_joint.urdf", plain.replace('name="lwr_a5"', 'name="lwr_a4"', 1))


if __name__ == "__main__":
    main()
