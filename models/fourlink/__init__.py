"""The paper's planar 4-link arm (spec section 1.6) as a URDF generated from
:class:`FourLinkParams`, and its loader.

Geometry (see README.md in this folder for the provenance of every number):
the arm moves in the world x-y plane; every joint axis is the world +z axis.
``base`` is welded to the world at the origin; ``link{k}`` (k = 1..4) has its
frame at joint k, its long axis along its own +x, and joint k+1 (or, for
link 4, the hand point) at ``(length, 0, 0)`` in its frame. With all joint
angles zero the arm lies on the world x axis, which is the paper's line
y = 0. Joint ``joint{k}`` rotates link k relative to link k-1 (relative
angles q1..q4, as in the paper). Gravity (Drake's default, -z) is normal to
the plane of motion and does not act on the arm; the DRM indices do not
depend on gravity anyway (it is absorbed in tau~, eq 6).

The generator also builds longer chains of the same kind
(:func:`planar_arm_urdf` with ``num_links``); the benchmark and the
humanoid-sized tests use a 20-link one.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

__all__ = [
    "FourLinkParams",
    "NUM_LINKS",
    "MODEL_NAME",
    "DEFAULT_URDF_PATH",
    "link_name",
    "joint_name",
    "planar_arm_urdf",
    "fourlink_urdf",
    "add_fourlink",
    "add_planar_arm",
    "link_tip_frames",
    "paper_configuration",
    "write_default_urdf",
]

NUM_LINKS = 4
MODEL_NAME = "fourlink"
DEFAULT_URDF_PATH = Path(__file__).with_name("fourlink.urdf")
"""The committed URDF, generated from ``FourLinkParams()``."""


def link_name(k: int) -> str:
    """Name of link k (1-based), as in the paper's numbering."""
    return f"link{k}"


def joint_name(k: int) -> str:
    """Name of joint k (1-based): the joint at the base of link k."""
    return f"joint{k}"


@dataclass(frozen=True)
class FourLinkParams:
    """Physical parameters of every link of the arm (all links are equal).

    Attributes:
        length: link length [m], joint axis to joint axis. Paper: 0.3.
        mass: link mass [kg]. Paper: 1.0.
        damping: viscous friction of each joint [N m s/rad]. Paper: 2.0.
        com_fraction: position of the link's centre of mass along the link,
            as a fraction of the length from its proximal joint (0 = at the
            joint, 1 = at the distal end). Not given by the paper; default
            0.5 (the middle, as for a uniform rod).
        link_inertia: rotational inertia of the link about its centre of mass
            and about the joint-axis direction [kg m^2]. Not given by the
            paper; ``None`` (default) means that of a uniform thin rod,
            ``mass * length**2 / 12`` (0.0075 kg m^2 for the paper's link).
    """

    length: float = 0.3
    mass: float = 1.0
    damping: float = 2.0
    com_fraction: float = 0.5
    link_inertia: float | None = None

    def __post_init__(self):
        for field in ("length", "mass", "damping", "com_fraction"):
            value = getattr(self, field)
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
                raise ValueError(f"FourLinkParams.{field} must be a finite number, got {value!r}")
        if self.link_inertia is not None and (
            not isinstance(self.link_inertia, (int, float)) or isinstance(self.link_inertia, bool) or not math.isfinite(self.link_inertia)
        ):
            raise ValueError(f"FourLinkParams.link_inertia must be a finite number or None, got {self.link_inertia!r}")
        if self.length <= 0:
            raise ValueError(f"FourLinkParams.length must be positive [m], got {self.length}")
        if self.mass <= 0:
            raise ValueError(f"FourLinkParams.mass must be positive [kg], got {self.mass}")
        if self.damping < 0:
            raise ValueError(f"FourLinkParams.damping must be non-negative [N m s/rad], got {self.damping}")
        if not 0.0 <= self.com_fraction <= 1.0:
            raise ValueError(f"FourLinkParams.com_fraction must be in [0, 1], got {self.com_fraction}")
        if self.link_inertia is not None and self.link_inertia < 0:
            raise ValueError(f"FourLinkParams.link_inertia must be non-negative [kg m^2], got {self.link_inertia}")
        if self.com_fraction == 0.0 and self.link_inertia is not None and self.link_inertia == 0.0:
            raise ValueError(
                "FourLinkParams.link_inertia = 0 with com_fraction = 0 puts a point mass on the joint axis: "
                "the mass matrix would be singular"
            )

    @property
    def com_offset(self) -> float:
        """Distance from the proximal joint to the centre of mass [m]."""
        return self.com_fraction * self.length

    @property
    def inertia_about_com(self) -> float:
        """The rotational inertia actually used [kg m^2] (resolves None)."""
        if self.link_inertia is None:
            return self.mass * self.length**2 / 12.0
        return float(self.link_inertia)

    def as_dict(self) -> dict:
        """Parameters with the inertia resolved (for reports)."""
        d = asdict(self)
        d["link_inertia"] = self.inertia_about_com
        d["link_inertia_default_uniform_rod"] = self.link_inertia is None
        return d


def _fmt(x: float) -> str:
    return repr(float(x))


def planar_arm_urdf(params: FourLinkParams | None = None, num_links: int = NUM_LINKS, name: str | None = None) -> str:
    """URDF text of a planar serial arm of ``num_links`` equal links.

    Inertia tensor of each link about its COM, in the link frame: Izz = Iyy =
    ``params.inertia_about_com`` (the thin-rod form; only Izz acts in the
    plane), Ixx = 0 (a thin rod about its own axis). Each joint is a URDF
    ``continuous`` joint about +z with ``<dynamics damping>`` and a
    ``SimpleTransmission`` (so Drake adds one JointActuator per joint, named
    like the joint). One cylinder visual per link (no collision geometry).
    """
    params = FourLinkParams() if params is None else params
    if not isinstance(num_links, int) or num_links < 1:
        raise ValueError(f"num_links must be a positive integer, got {num_links!r}")
    name = (MODEL_NAME if num_links == NUM_LINKS else f"planar_arm_{num_links}") if name is None else name
    length = params.length
    inertia = params.inertia_about_com
    radius = 0.02
    lines = [
        '<?xml version="1.0"?>',
        "<!-- Generated by models/fourlink/__init__.py:planar_arm_urdf from",
        f"     {params!r}, num_links={num_links}.",
        "     Do not edit by hand; regenerate (see models/fourlink/README.md). -->",
        f'<robot name="{name}">',
        '  <link name="world"/>',
        '  <link name="base"/>',
        '  <joint name="weld_base" type="fixed">',
        '    <parent link="world"/>',
        '    <child link="base"/>',
        '    <origin xyz="0 0 0" rpy="0 0 0"/>',
        "  </joint>",
    ]
    for k in range(1, num_links + 1):
        parent = "base" if k == 1 else link_name(k - 1)
        joint_x = 0.0 if k == 1 else length
        lines += [
            f'  <link name="{link_name(k)}">',
            "    <inertial>",
            f'      <origin xyz="{_fmt(params.com_offset)} 0 0" rpy="0 0 0"/>',
            f'      <mass value="{_fmt(params.mass)}"/>',
            f'      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="{_fmt(inertia)}" iyz="0.0" izz="{_fmt(inertia)}"/>',
            "    </inertial>",
            "    <visual>",
            f'      <origin xyz="{_fmt(length / 2)} 0 0" rpy="0 {_fmt(math.pi / 2)} 0"/>',
            f'      <geometry><cylinder radius="{_fmt(radius)}" length="{_fmt(length)}"/></geometry>',
            "    </visual>",
            "  </link>",
            f'  <joint name="{joint_name(k)}" type="continuous">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{link_name(k)}"/>',
            f'    <origin xyz="{_fmt(joint_x)} 0 0" rpy="0 0 0"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <dynamics damping="{_fmt(params.damping)}"/>',
            "  </joint>",
            f'  <transmission name="{joint_name(k)}_transmission">',
            "    <type>transmission_interface/SimpleTransmission</type>",
            f'    <joint name="{joint_name(k)}"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>',
            f'    <actuator name="{joint_name(k)}"><mechanicalReduction>1</mechanicalReduction></actuator>',
            "  </transmission>",
        ]
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def fourlink_urdf(params: FourLinkParams | None = None) -> str:
    """URDF text of the paper's 4-link arm."""
    return planar_arm_urdf(params, NUM_LINKS)


def write_default_urdf(path: str | Path = DEFAULT_URDF_PATH) -> Path:
    """Regenerate the committed ``fourlink.urdf`` from ``FourLinkParams()``."""
    path = Path(path)
    path.write_text(fourlink_urdf(FourLinkParams()))
    return path


def add_planar_arm(plant, params: FourLinkParams | None = None, num_links: int = NUM_LINKS, name: str | None = None):
    """Parse a planar arm into ``plant`` (before Finalize); returns its
    ModelInstanceIndex. The base is welded to the world by the URDF."""
    from pydrake.multibody.parsing import Parser

    parser = Parser(plant)
    (model_instance,) = parser.AddModelsFromString(planar_arm_urdf(params, num_links, name), "urdf")
    return model_instance


def add_fourlink(plant, params: FourLinkParams | None = None):
    """Parse the 4-link arm into ``plant`` (before Finalize); returns its
    ModelInstanceIndex."""
    return add_planar_arm(plant, params, NUM_LINKS)


def link_tip_frames(plant, model_instance, params: FourLinkParams | None = None, num_links: int = NUM_LINKS):
    """``[(frame_Lk, p_LkTip_Lk), ...]`` for k = 1..num_links: each link's body
    frame and its distal tip point in that frame (the last is the hand)."""
    params = FourLinkParams() if params is None else params
    p_tip = np.array([params.length, 0.0, 0.0])
    return [(plant.GetBodyByName(link_name(k), model_instance).body_frame(), p_tip.copy()) for k in range(1, num_links + 1)]


def paper_configuration(q2, q4) -> np.ndarray:
    """Joint angles (..., 4) [rad] with the paper's constraint that the tip of
    link 2 and the hand stay on y = 0: ``q1 = -q2/2``, ``q3 = -(q2 + q4)/2``."""
    q2 = np.asarray(q2, dtype=float)
    q4 = np.asarray(q4, dtype=float)
    q2, q4 = np.broadcast_arrays(q2, q4)
    return np.stack([-q2 / 2.0, q2, -(q2 + q4) / 2.0, q4], axis=-1)
