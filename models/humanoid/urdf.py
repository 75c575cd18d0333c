"""The humanoid's URDF text, generated from the parameter table.

generate.py writes it to humanoid.urdf. The model (x forward, y left, z up; every pitch joint about +y):

    world -base_x(prismatic x)-> base_x_link -base_z(prismatic z)-> base_z_link
      -base_pitch(revolute y)-> waist
    waist -{side}_hip-> {side}_upper_leg -{side}_knee-> {side}_lower_leg
      -{side}_ankle-> {side}_foot
    waist -waist_pitch-> waist_roll_link -waist_roll(about +x)-> lower_body
      -middle_body_pitch-> middle_body -upper_body_pitch-> upper_body
    upper_body -neck-> head ;  upper_body -{side}_shoulder-> {side}_upper_arm
      -{side}_elbow-> {side}_lower_arm -{side}_wrist-> {side}_hand

Every joint frame is parallel to its parent's at zero angles; at zero the
humanoid stands straight with arms hanging. Each link's mass is a uniform
solid (parameters.yaml `solids`), its centre at the middle of the segment.
"""

from __future__ import annotations

from pathlib import Path

from models.humanoid.params import HumanoidParams

SIDES = ("left", "right")
URDF_PATH = Path(__file__).resolve().parent / "humanoid.urdf"

# Every actuated joint: name ("{side}" for one per side), parent link, child
# link, axis, joint-origin key (see _joint_origin), the Table 1 link whose
# damping d the joint gets (the link it moves), joint-limit kind.
JOINTS = (
    ("{side}_hip", "waist", "{side}_upper_leg", "y", "hip", "upper_leg", "hip"),
    ("{side}_knee", "{side}_upper_leg", "{side}_lower_leg", "y", "knee",
     "lower_leg", "knee"),
    ("{side}_ankle", "{side}_lower_leg", "{side}_foot", "y", "ankle", "foot",
     "ankle"),
    ("waist_pitch", "waist", "waist_roll_link", "y", "zero", "waist",
     "waist_pitch"),
    ("waist_roll", "waist_roll_link", "lower_body", "x", "zero", "lower_body",
     "waist_roll"),
    ("middle_body_pitch", "lower_body", "middle_body", "y", "lower_body_top",
     "middle_body", "middle_body_pitch"),
    ("upper_body_pitch", "middle_body", "upper_body", "y", "middle_body_top",
     "upper_body", "upper_body_pitch"),
    ("{side}_shoulder", "upper_body", "{side}_upper_arm", "y", "shoulder",
     "upper_arm", "shoulder"),
    ("{side}_elbow", "{side}_upper_arm", "{side}_lower_arm", "y", "elbow",
     "lower_arm", "elbow"),
    ("{side}_wrist", "{side}_lower_arm", "{side}_hand", "y", "wrist", "hand",
     "wrist"),
    ("neck", "upper_body", "head", "y", "upper_body_top", "head", "neck"),
)
_AXES = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}
# Links drawn with each color key.
_LINK_COLOR = {
    "waist": "waist", "lower_body": "trunk", "middle_body": "trunk",
    "upper_body": "trunk", "head": "head", "upper_arm": "arm",
    "lower_arm": "arm", "hand": "arm", "upper_leg": "leg", "lower_leg": "leg",
    "foot": "foot",
}
# Velocity limit written into the URDF (Drake does not enforce it) [rad/s].
_VELOCITY_LIMIT = 100.0


def actuated_joint_names() -> tuple[str, ...]:
    """The 17 actuated joints in model (URDF) order."""
    names = []
    for joint in JOINTS:
        if "{side}" in joint[0]:
            names.extend(joint[0].format(side=side) for side in SIDES)
        else:
            names.append(joint[0])
    return tuple(names)


def _side_sign(side: str) -> float:
    return 1.0 if side == "left" else -1.0


def _joint_origin(key: str, side: str, p: HumanoidParams) -> tuple:
    L = p.links
    s = _side_sign(side) if side else 0.0
    return {
        "hip": (0.0, s * p.hip_half_width, 0.0),
        "knee": (0.0, 0.0, -L["upper_leg"].length),
        "ankle": (0.0, 0.0, -L["lower_leg"].length),
        "zero": (0.0, 0.0, 0.0),
        "lower_body_top": (0.0, 0.0, L["lower_body"].length),
        "middle_body_top": (0.0, 0.0, L["middle_body"].length),
        "upper_body_top": (0.0, 0.0, L["upper_body"].length),
        "shoulder": (0.0, s * p.shoulder_half_width,
                     L["upper_body"].length - p.shoulder_drop),
        "elbow": (0.0, 0.0, -L["upper_arm"].length),
        "wrist": (0.0, 0.0, -L["lower_arm"].length),
    }[key]


def link_solid(link: str, p: HumanoidParams) -> tuple:
    """(shape, size, center) of a Table 1 link's solid in its body frame.

    shape "box": size = (x, y, z) extents; "cylinder": size = (radius,
    length), axis z; "sphere": size = (radius,). Used for the inertia, the
    visual geometry and the vls-model picture.
    """
    row = p.links[link]
    d = row.dims
    if link == "foot":
        size = (p.toe_x - p.heel_x, p.sole_width, row.length)
        return "box", size, (0.5 * (p.toe_x + p.heel_x), 0.0,
                             -0.5 * row.length)
    if link == "waist":
        return "box", (d["depth"], row.length, d["height"]), (0.0, 0.0, 0.0)
    hangs = link in ("upper_leg", "lower_leg", "upper_arm", "lower_arm",
                     "hand")
    center = (0.0, 0.0, -0.5 * row.length if hangs else 0.5 * row.length)
    if row.shape == "sphere":
        return "sphere", (0.5 * row.length,), center
    if row.shape == "cylinder":
        return "cylinder", (d["radius"], row.length), center
    return "box", (d["depth"], d["width"], row.length), center


def solid_inertia(shape: str, size: tuple, mass: float) -> tuple:
    """Principal moments (Ixx, Iyy, Izz) of a uniform solid about its centre."""
    if shape == "box":
        a, b, c = size
        return (mass * (b * b + c * c) / 12.0, mass * (a * a + c * c) / 12.0,
                mass * (a * a + b * b) / 12.0)
    if shape == "cylinder":
        r, h = size
        i = mass * (3.0 * r * r + h * h) / 12.0
        return (i, i, 0.5 * mass * r * r)
    r = size[0]
    i = 0.4 * mass * r * r
    return (i, i, i)


def contact_points(p: HumanoidParams) -> dict[str, tuple]:
    """Contact sphere centres in the foot frame, heel spheres first.

    Keys: heel_left, heel_right, toe_left, toe_right (left = +y edge of the
    sole). Each sphere's bottom lies on the sole plane z = -ankle_height.
    """
    z = -p.ankle_height + p.contact_sphere_radius
    w = 0.5 * p.sole_width
    return {
        "heel_left": (p.heel_x, w, z), "heel_right": (p.heel_x, -w, z),
        "toe_left": (p.toe_x, w, z), "toe_right": (p.toe_x, -w, z),
    }


def _f(x: float) -> str:
    text = f"{x:.12g}"
    return "0" if text == "-0" else text


def _xyz(v) -> str:
    return " ".join(_f(x) for x in v)


def _geometry_xml(shape: str, size: tuple) -> str:
    if shape == "box":
        return f'<box size="{_xyz(size)}"/>'
    if shape == "cylinder":
        return f'<cylinder radius="{_f(size[0])}" length="{_f(size[1])}"/>'
    return f'<sphere radius="{_f(size[0])}"/>'


def _massless_link(name: str) -> list[str]:
    return [
        f'  <link name="{name}">',
        "    <inertial>",
        '      <mass value="0"/>',
        '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
        "    </inertial>",
        "  </link>",
    ]


def _collision(name: str, origin, geometry_xml: str,
               p: HumanoidParams) -> list[str]:
    """A collision element with the table's ground-contact properties."""
    return [
        f'    <collision name="{name}">',
        f'      <origin xyz="{_xyz(origin)}" rpy="0 0 0"/>',
        f"      <geometry>{geometry_xml}</geometry>",
        "      <drake:proximity_properties>",
        f'        <drake:mu_static value="{_f(p.friction)}"/>',
        f'        <drake:mu_dynamic value="{_f(p.friction)}"/>',
        f'        <drake:point_contact_stiffness '
        f'value="{_f(p.point_contact_stiffness)}"/>',
        f'        <drake:hunt_crossley_dissipation '
        f'value="{_f(p.hunt_crossley_dissipation)}"/>',
        f'        <drake:relaxation_time '
        f'value="{_f(p.relaxation_time)}"/>',
        "      </drake:proximity_properties>",
        "    </collision>",
    ]


def _body_link(body: str, table_link: str, p: HumanoidParams) -> list[str]:
    row = p.links[table_link]
    shape, size, center = link_solid(table_link, p)
    ixx, iyy, izz = solid_inertia(shape, size, row.mass)
    color = p.colors[_LINK_COLOR[table_link]]
    lines = [
        f'  <link name="{body}">',
        f"    <!-- Table 1 {table_link}: l = {_f(row.length)} m, "
        f"m = {_f(row.mass)} kg; uniform {shape} -->",
        "    <inertial>",
        f'      <origin xyz="{_xyz(center)}" rpy="0 0 0"/>',
        f'      <mass value="{_f(row.mass)}"/>',
        f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" '
        f'iyz="0" izz="{_f(izz)}"/>',
        "    </inertial>",
        f'    <visual name="{body}_visual">',
        f'      <origin xyz="{_xyz(center)}" rpy="0 0 0"/>',
        f"      <geometry>{_geometry_xml(shape, size)}</geometry>",
        f'      <material name="{_LINK_COLOR[table_link]}">'
        f'<color rgba="{_xyz(color)}"/></material>',
        "    </visual>",
    ]
    if table_link != "foot":
        # Body collision geometry (the visual solid): only so that a robot
        # that falls lands on its body instead of sinking through the floor,
        # and the gait-state system can report the fall from the contact.
        # The robot's own geometries never collide with each other (see the
        # collision filter group at the end of the file).
        lines += _collision(f"{body}_collision", center,
                            _geometry_xml(shape, size), p)
    if table_link == "foot":
        side = body.split("_")[0]
        r = p.contact_sphere_radius
        for corner, center_c in contact_points(p).items():
            lines += _collision(f"{side}_{corner}", center_c,
                                f'<sphere radius="{_f(r)}"/>', p)
            lines += [
                f'    <visual name="{side}_{corner}_visual">',
                f'      <origin xyz="{_xyz(center_c)}" rpy="0 0 0"/>',
                f'      <geometry><sphere radius="{_f(r)}"/></geometry>',
                f'      <material name="contact"><color '
                f'rgba="{_xyz(p.colors["contact"])}"/></material>',
                "    </visual>",
            ]
    lines.append("  </link>")
    return lines


def _joint(name, jtype, parent, child, origin, axis, *, limits=None,
           damping=None, effort=None) -> list[str]:
    lines = [
        f'  <joint name="{name}" type="{jtype}">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{child}"/>',
        f'    <origin xyz="{_xyz(origin)}" rpy="0 0 0"/>',
        f'    <axis xyz="{_AXES[axis]}"/>',
    ]
    if limits is not None:
        lines.append(
            f'    <limit lower="{_f(limits[0])}" upper="{_f(limits[1])}" '
            f'effort="{_f(effort)}" velocity="{_f(_VELOCITY_LIMIT)}"/>')
    if damping is not None:
        lines.append(f'    <dynamics damping="{_f(damping)}"/>')
    lines.append("  </joint>")
    return lines


def humanoid_urdf(params: HumanoidParams, *, planar_base: bool = True) -> str:
    """The humanoid as URDF text.

    planar_base=True (the committed humanoid.urdf): the waist hangs from the
    world through base_x, base_z, base_pitch. planar_base=False: no base
    chain (the loader welds or pins a foot to the world instead).
    """
    p = params
    out = [
        '<?xml version="1.0"?>',
        "<!-- GENERATED by `python -m models.humanoid.generate` from "
        "parameters.yaml. Do not edit. -->",
        '<robot name="humanoid" xmlns:drake="http://drake.mit.edu">',
    ]
    if planar_base:
        out += ["  <!-- Sagittal-plane base: massless links, plain coordinates "
                "(x forward, z up, pitch about +y). -->"]
        out += _massless_link("base_x_link") + _massless_link("base_z_link")
        out += _joint("base_x", "prismatic", "world", "base_x_link",
                      (0, 0, 0), "x")
        out += _joint("base_z", "prismatic", "base_x_link", "base_z_link",
                      (0, 0, 0), "z")
        out += _joint("base_pitch", "revolute", "base_z_link", "waist",
                      (0, 0, 0), "y")
    out += _body_link("waist", "waist", p)
    out += ["  <!-- Massless link between waist_pitch and waist_roll (see "
            "README). -->"]
    out += _massless_link("waist_roll_link")
    for body in ("lower_body", "middle_body", "upper_body", "head"):
        out += _body_link(body, body, p)
    for side in SIDES:
        for link in ("upper_leg", "lower_leg", "foot", "upper_arm",
                     "lower_arm", "hand"):
            out += _body_link(f"{side}_{link}", link, p)
    names = []
    for (name, parent, child, axis, origin_key, table_link,
         kind) in JOINTS:
        for side in (SIDES if "{side}" in name else ("",)):
            jname = name.format(side=side)
            names.append(jname)
            out += _joint(jname, "revolute", parent.format(side=side),
                          child.format(side=side),
                          _joint_origin(origin_key, side, p), axis,
                          limits=p.joint_limits[kind],
                          damping=p.links[table_link].damping,
                          effort=p.effort_limit)
    for jname in names:
        out += [
            f'  <transmission name="{jname}_transmission">',
            "    <type>transmission_interface/SimpleTransmission</type>",
            f'    <joint name="{jname}">',
            "      <hardwareInterface>hardware_interface/EffortJointInterface"
            "</hardwareInterface>",
            "    </joint>",
            f'    <actuator name="{jname}">',
            "      <mechanicalReduction>1</mechanicalReduction>",
            "    </actuator>",
            "  </transmission>",
        ]
    # No self-collision: the legs are confined to the sagittal plane and the
    # arms hang beside the trunk, so the robot's own geometries may overlap.
    out += ['  <drake:collision_filter_group name="humanoid_body">']
    out += [f'    <drake:member link="{link}"/>' for link in _collision_links()]
    out += ['    <drake:ignored_collision_filter_group name="humanoid_body"/>',
            "  </drake:collision_filter_group>"]
    out.append("</robot>")
    return "\n".join(out) + "\n"


def _collision_links() -> list[str]:
    """Every link that carries collision geometry."""
    links = ["waist", "lower_body", "middle_body", "upper_body", "head"]
    for side in SIDES:
        links += [f"{side}_{link}" for link in ("upper_leg", "lower_leg",
                                                 "foot", "upper_arm",
                                                 "lower_arm", "hand")]
    return links
