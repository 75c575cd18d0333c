"""The humanoid's parameter table (parameters.yaml): typed, validated.

Errors name the offending entry, e.g. ``table1.head.mass``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from pydrake.common.yaml import yaml_load_file

DEFAULT_PARAMETERS_PATH = Path(__file__).resolve().parent / "parameters.yaml"

# Table 1 rows, in the paper's order.
TABLE1_LINKS = (
    "head", "upper_body", "middle_body", "lower_body", "upper_arm",
    "lower_arm", "hand", "waist", "upper_leg", "lower_leg", "foot",
)
# Links that appear twice in the body (one per side).
PAIRED_LINKS = ("upper_arm", "lower_arm", "hand", "upper_leg", "lower_leg",
                "foot")
# The Table 1 lengths whose sum is the standing height (see README.md).
HEIGHT_STACK = ("foot", "lower_leg", "upper_leg", "lower_body", "middle_body",
                "upper_body", "head")
# Joint-limit table keys: one per joint kind (sided joints share a row).
JOINT_KINDS = (
    "hip", "knee", "ankle", "waist_pitch", "waist_roll", "middle_body_pitch",
    "upper_body_pitch", "shoulder", "elbow", "wrist", "neck",
)
COLOR_KEYS = ("trunk", "head", "arm", "leg", "foot", "waist", "contact")
# The solid each link may be given, with the dimension keys it needs.
SOLID_KEYS = {
    "head": {"sphere": ()},
    "upper_body": {"box": ("depth", "width")},
    "middle_body": {"box": ("depth", "width")},
    "lower_body": {"box": ("depth", "width")},
    "upper_arm": {"cylinder": ("radius",)},
    "lower_arm": {"cylinder": ("radius",)},
    "hand": {"box": ("depth", "width")},
    "waist": {"box": ("depth", "height")},
    "upper_leg": {"cylinder": ("radius",)},
    "lower_leg": {"cylinder": ("radius",)},
}
_TOP_LEVEL_KEYS = ("table1", "totals", "solids", "foot", "shoulder", "contact",
                   "joint_limits", "effort_limit", "colors")


@dataclass(frozen=True)
class LinkParams:
    """One Table 1 row plus the chosen solid.

    length [m], mass [kg], damping [N*m*s/rad] of the link's inboard joint;
    shape in ("box", "cylinder", "sphere"); dims: the solid's chosen
    dimensions [m] (keys as in parameters.yaml).
    """
    name: str
    length: float
    mass: float
    damping: float
    shape: str
    dims: Mapping[str, float]


@dataclass(frozen=True)
class HumanoidParams:
    """Everything in parameters.yaml (see the comments there and README.md)."""
    links: Mapping[str, LinkParams]
    total_mass: float            # Table 1 total [kg]
    total_height: float          # Table 1 total [m]
    heel_x: float                # foot frame, heel contact line x [m]
    toe_x: float                 # foot frame, toe contact line x [m]
    sole_width: float            # [m]
    contact_sphere_radius: float  # [m]
    shoulder_half_width: float   # [m]
    shoulder_drop: float         # [m] below the neck
    friction: float              # Coulomb, static = dynamic
    point_contact_stiffness: float  # [N/m]
    hunt_crossley_dissipation: float  # [s/m]
    relaxation_time: float       # [s]
    joint_limits: Mapping[str, tuple[float, float]]  # kind -> (lower, upper) [rad]
    effort_limit: float          # [N*m]
    colors: Mapping[str, tuple[float, float, float, float]]
    source: str                  # the file the table was read from

    @property
    def hip_half_width(self) -> float:
        """Half the Table 1 waist length (the hip width) [m]."""
        return 0.5 * self.links["waist"].length

    @property
    def ankle_height(self) -> float:
        """Table 1 foot length: sole plane to ankle axis [m]."""
        return self.links["foot"].length

    @property
    def body_mass(self) -> float:
        """Sum of all link masses, paired links counted twice [kg]."""
        return sum(link.mass * (2 if name in PAIRED_LINKS else 1)
                   for name, link in self.links.items())

    @property
    def standing_height(self) -> float:
        """Sole to head top, all joints at zero [m]."""
        return sum(self.links[name].length for name in HEIGHT_STACK)


def _require_mapping(value, entry: str, source: str) -> dict:
    if not isinstance(value, dict):
        raise ValueError(f"{source}: entry '{entry}' must be a mapping, "
                         f"got {value!r}")
    return value


def _check_keys(mapping: dict, allowed, entry: str, source: str,
                required=None) -> None:
    prefix = f"{entry}." if entry else ""
    for key in mapping:
        if key not in allowed:
            raise ValueError(f"{source}: unknown entry '{prefix}{key}'")
    for key in (allowed if required is None else required):
        if key not in mapping:
            raise ValueError(f"{source}: missing entry '{prefix}{key}'")


def _number(value, entry: str, source: str, *, positive=False,
            nonnegative=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{source}: entry '{entry}' must be a number, "
                         f"got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{source}: entry '{entry}' must be finite, "
                         f"got {value!r}")
    if positive and not value > 0:
        raise ValueError(f"{source}: entry '{entry}' must be positive, "
                         f"got {value!r}")
    if nonnegative and value < 0:
        raise ValueError(f"{source}: entry '{entry}' must be non-negative, "
                         f"got {value!r}")
    return value


def load_humanoid_params(path: str | Path | None = None) -> HumanoidParams:
    """Reads and validates a parameter table (default: parameters.yaml here).

    Raises FileNotFoundError for a missing file and ValueError naming the
    entry for unknown or missing entries, non-positive masses, lengths or
    dimensions, inconsistent totals and inverted joint limits.
    """
    path = DEFAULT_PARAMETERS_PATH if path is None else Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"humanoid parameter file not found: {path}")
    source = str(path)
    try:
        data = yaml_load_file(filename=source)
    except Exception as e:  # Drake's YAML reader raises RuntimeError.
        raise ValueError(f"{source}: not a readable YAML file: "
                         f"{str(e).splitlines()[0]}") from None
    data = _require_mapping(data, "(top level)", source)
    _check_keys(data, _TOP_LEVEL_KEYS, "", source)

    table1 = _require_mapping(data["table1"], "table1", source)
    _check_keys(table1, TABLE1_LINKS, "table1", source)
    solids = _require_mapping(data["solids"], "solids", source)
    _check_keys(solids, tuple(SOLID_KEYS), "solids", source)
    links = {}
    for name in TABLE1_LINKS:
        entry = f"table1.{name}"
        row = _require_mapping(table1[name], entry, source)
        _check_keys(row, ("length", "mass", "damping"), entry, source)
        length = _number(row["length"], f"{entry}.length", source,
                         positive=True)
        mass = _number(row["mass"], f"{entry}.mass", source, positive=True)
        damping = _number(row["damping"], f"{entry}.damping", source,
                          nonnegative=True)
        if name == "foot":
            shape, dims = "box", {}
        else:
            sentry = f"solids.{name}"
            solid = _require_mapping(solids[name], sentry, source)
            shape = solid.get("shape")
            if shape not in SOLID_KEYS[name]:
                raise ValueError(
                    f"{source}: entry '{sentry}.shape' must be one of "
                    f"{sorted(SOLID_KEYS[name])}, got {shape!r}")
            keys = SOLID_KEYS[name][shape]
            _check_keys(solid, ("shape",) + keys, sentry, source)
            dims = {key: _number(solid[key], f"{sentry}.{key}", source,
                                 positive=True) for key in keys}
        links[name] = LinkParams(name=name, length=length, mass=mass,
                                 damping=damping, shape=shape, dims=dims)

    totals = _require_mapping(data["totals"], "totals", source)
    _check_keys(totals, ("mass", "height"), "totals", source)
    total_mass = _number(totals["mass"], "totals.mass", source, positive=True)
    total_height = _number(totals["height"], "totals.height", source,
                           positive=True)

    foot = _require_mapping(data["foot"], "foot", source)
    _check_keys(foot, ("heel_x", "toe_x", "sole_width",
                       "contact_sphere_radius"), "foot", source)
    heel_x = _number(foot["heel_x"], "foot.heel_x", source)
    toe_x = _number(foot["toe_x"], "foot.toe_x", source)
    if not heel_x < 0 < toe_x:
        raise ValueError(f"{source}: entries 'foot.heel_x' < 0 < 'foot.toe_x' "
                         f"required (ankle between heel and toe), got "
                         f"{heel_x}, {toe_x}")
    sole_width = _number(foot["sole_width"], "foot.sole_width", source,
                         positive=True)
    radius = _number(foot["contact_sphere_radius"],
                     "foot.contact_sphere_radius", source, positive=True)

    shoulder = _require_mapping(data["shoulder"], "shoulder", source)
    _check_keys(shoulder, ("half_width", "drop"), "shoulder", source)
    shoulder_half_width = _number(shoulder["half_width"],
                                  "shoulder.half_width", source, positive=True)
    shoulder_drop = _number(shoulder["drop"], "shoulder.drop", source,
                            nonnegative=True)

    contact = _require_mapping(data["contact"], "contact", source)
    _check_keys(contact, ("friction", "point_contact_stiffness",
                          "hunt_crossley_dissipation", "relaxation_time"),
                "contact", source)
    friction = _number(contact["friction"], "contact.friction", source,
                       positive=True)
    stiffness = _number(contact["point_contact_stiffness"],
                        "contact.point_contact_stiffness", source,
                        positive=True)
    dissipation = _number(contact["hunt_crossley_dissipation"],
                          "contact.hunt_crossley_dissipation", source,
                          nonnegative=True)
    relaxation = _number(contact["relaxation_time"], "contact.relaxation_time",
                         source, nonnegative=True)

    limits_in = _require_mapping(data["joint_limits"], "joint_limits", source)
    _check_keys(limits_in, JOINT_KINDS, "joint_limits", source)
    joint_limits = {}
    for kind in JOINT_KINDS:
        entry = f"joint_limits.{kind}"
        pair = limits_in[kind]
        if not isinstance(pair, list) or len(pair) != 2:
            raise ValueError(f"{source}: entry '{entry}' must be "
                             f"[lower, upper], got {pair!r}")
        lower = _number(pair[0], entry, source)
        upper = _number(pair[1], entry, source)
        if not lower < upper:
            raise ValueError(f"{source}: entry '{entry}' needs lower < upper, "
                             f"got {pair!r}")
        joint_limits[kind] = (lower, upper)
    if joint_limits["knee"][0] < 0:
        raise ValueError(f"{source}: entry 'joint_limits.knee' lower limit "
                         f"must be >= 0 (a knee cannot hyperextend)")
    if joint_limits["elbow"][1] > 0:
        raise ValueError(f"{source}: entry 'joint_limits.elbow' upper limit "
                         f"must be <= 0 (an elbow cannot hyperextend)")
    effort_limit = _number(data["effort_limit"], "effort_limit", source,
                           positive=True)

    colors_in = _require_mapping(data["colors"], "colors", source)
    _check_keys(colors_in, COLOR_KEYS, "colors", source)
    colors = {}
    for key in COLOR_KEYS:
        rgba = colors_in[key]
        if (not isinstance(rgba, list) or len(rgba) != 4 or not all(
                0 <= _number(c, f"colors.{key}", source) <= 1 for c in rgba)):
            raise ValueError(f"{source}: entry 'colors.{key}' must be four "
                             f"numbers in [0, 1], got {rgba!r}")
        colors[key] = tuple(float(c) for c in rgba)

    params = HumanoidParams(
        links=links, total_mass=total_mass, total_height=total_height,
        heel_x=heel_x, toe_x=toe_x, sole_width=sole_width,
        contact_sphere_radius=radius,
        shoulder_half_width=shoulder_half_width, shoulder_drop=shoulder_drop,
        friction=friction, point_contact_stiffness=stiffness,
        hunt_crossley_dissipation=dissipation, relaxation_time=relaxation,
        joint_limits=joint_limits, effort_limit=effort_limit, colors=colors,
        source=source)
    if abs(params.body_mass - total_mass) > 1e-9 * total_mass:
        raise ValueError(
            f"{source}: entry 'totals.mass' is {total_mass} kg but the table1 "
            f"masses (paired links twice) sum to {params.body_mass:.6g} kg")
    if abs(params.standing_height - total_height) > 1e-9 * total_height:
        raise ValueError(
            f"{source}: entry 'totals.height' is {total_height} m but the "
            f"table1 lengths {'+'.join(HEIGHT_STACK)} sum to "
            f"{params.standing_height:.6g} m")
    if shoulder_drop >= links["upper_body"].length:
        raise ValueError(f"{source}: entry 'shoulder.drop' must be less than "
                         f"table1.upper_body.length")
    return params
