"""Generates the Drake-native Shadow Hand and UR10e URDF files in ``models/``.

The numbers below are the published kinematic and inertial parameters of the
Shadow Dexterous Hand E3M5 (right) and of the UR10e. They were read from the
manufacturers' descriptions (Shadow's ``sr_hand.urdf``, Universal Robots' DH
table); the geometry is our own: capsules and boxes chosen for compliant
hydroelastic contact, and simple visual shapes.

Run ``python tools/generate_models.py`` after changing a parameter; the tests
check that the committed files are what this script writes.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

MODELS = Path(__file__).resolve().parent.parent / "models"

# Hydroelastic pads, against rigid objects. 3e6 Pa, meshed at 16 mm: with the
# 15-22 mm squeeze of the grip margin the first choice, 3e5 Pa at 8 mm,
# pressed fingers into each other and the object over 500+ contact polygons
# (a trial cost 2.6 s); at 1e6 Pa (measured at 15 ms steps) the size and
# pose trials failed in the same places but for slips within 1 mm of the
# 1 cm bound, at 1.3x the wall time of 3e6.
PAD_MODULUS = 3.0e6  # Pa
PALM_MODULUS = 1.0e6  # Pa
HC_DISSIPATION = 5.0  # s/m
PAD_MU = 1.0  # rubber-like pad on a 3D-printed part
# m; coarser than a finger (its capsule is then meshed coarsest). At 8 mm a
# squeezed sphere grasp had 520 contact polygons against 210 at 16 mm, and
# took twice the wall time for the same verdicts.
PAD_RESOLUTION = 0.016


def _f(x: float) -> str:
    return f"{x:.9g}"


def _v(xs) -> str:
    return " ".join(_f(x) for x in xs)


@dataclass
class Geom:
    kind: str  # "capsule", "cylinder", "box", "sphere"
    size: tuple  # capsule/cylinder: (radius, length); box: (x, y, z); sphere: (r,)
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)
    modulus: float = PAD_MODULUS
    resolution: float = PAD_RESOLUTION

    def geometry_xml(self) -> str:
        if self.kind == "capsule":
            return f'<capsule radius="{_f(self.size[0])}" length="{_f(self.size[1])}"/>'
        if self.kind == "cylinder":
            return (
                f'<cylinder radius="{_f(self.size[0])}" length="{_f(self.size[1])}"/>'
            )
        if self.kind == "box":
            return f'<box size="{_v(self.size)}"/>'
        if self.kind == "sphere":
            return f'<sphere radius="{_f(self.size[0])}"/>'
        raise ValueError(self.kind)


@dataclass
class Link:
    name: str
    mass: float
    com: tuple
    inertia: tuple  # ixx, iyy, izz (the Shadow URDF lists diagonal inertias)
    collisions: list[Geom] = field(default_factory=list)
    visuals: list[Geom] = field(default_factory=list)
    material: str = "dark"


@dataclass
class Joint:
    name: str
    parent: str
    child: str
    xyz: tuple
    rpy: tuple = (0.0, 0.0, 0.0)
    axis: tuple | None = None  # None: fixed
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 0.0
    velocity: float = 0.0
    damping: float = 0.0
    mimic: str | None = None
    actuated: bool = True
    rotor_inertia: float = 0.0


def _link_xml(link: Link, material: str) -> str:
    ixx, iyy, izz = link.inertia
    out = [f'  <link name="{link.name}">']
    out.append(
        f'    <inertial><origin xyz="{_v(link.com)}" rpy="0 0 0"/>'
        f'<mass value="{_f(link.mass)}"/>'
        f'<inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" '
        f'izz="{_f(izz)}"/></inertial>'
    )
    for k, g in enumerate(link.visuals or link.collisions):
        out.append(
            f'    <visual name="{link.name}_visual_{k}"><origin xyz="{_v(g.xyz)}" '
            f'rpy="{_v(g.rpy)}"/><geometry>{g.geometry_xml()}</geometry>'
            f'<material name="{material}"/></visual>'
        )
    for k, g in enumerate(link.collisions):
        out.append(
            f'    <collision name="{link.name}_collision_{k}"><origin '
            f'xyz="{_v(g.xyz)}" rpy="{_v(g.rpy)}"/><geometry>{g.geometry_xml()}'
            "</geometry>"
        )
        out.append(
            "      <drake:proximity_properties><drake:compliant_hydroelastic/>"
            f'<drake:hydroelastic_modulus value="{_f(g.modulus)}"/>'
            f'<drake:mesh_resolution_hint value="{_f(g.resolution)}"/>'
            f'<drake:hunt_crossley_dissipation value="{_f(HC_DISSIPATION)}"/>'
            f'<drake:mu_dynamic value="{_f(PAD_MU)}"/>'
            f'<drake:mu_static value="{_f(PAD_MU)}"/>'
            "</drake:proximity_properties>"
        )
        out.append("    </collision>")
    out.append("  </link>")
    return "\n".join(out)


def _joint_xml(j: Joint, with_mimic: bool) -> str:
    kind = "fixed" if j.axis is None else "revolute"
    out = [f'  <joint name="{j.name}" type="{kind}">']
    out.append(f'    <parent link="{j.parent}"/><child link="{j.child}"/>')
    out.append(f'    <origin xyz="{_v(j.xyz)}" rpy="{_v(j.rpy)}"/>')
    if j.axis is not None:
        out.append(f'    <axis xyz="{_v(j.axis)}"/>')
        out.append(
            f'    <limit lower="{_f(j.lower)}" upper="{_f(j.upper)}" '
            f'effort="{_f(j.effort)}" velocity="{_f(j.velocity)}"/>'
        )
        out.append(f'    <dynamics damping="{_f(j.damping)}" friction="0"/>')
        if with_mimic and j.mimic:
            out.append(f'    <mimic joint="{j.mimic}" multiplier="1" offset="0"/>')
    out.append("  </joint>")
    return "\n".join(out)


def _transmission_xml(j: Joint) -> str:
    return (
        f'  <transmission name="{j.name}_tran"><type>'
        "transmission_interface/SimpleTransmission</type>"
        f'<joint name="{j.name}"><hardwareInterface>'
        "hardware_interface/EffortJointInterface</hardwareInterface></joint>"
        f'<actuator name="{j.name}_motor"><mechanicalReduction>1'
        "</mechanicalReduction>"
        + (
            f'<drake:rotor_inertia value="{_f(j.rotor_inertia)}"/>'
            '<drake:gear_ratio value="1"/>'
            if j.rotor_inertia > 0
            else ""
        )
        + "</actuator></transmission>"
    )


def _urdf(
    name: str,
    links: list[Link],
    joints: list[Joint],
    frames: list[tuple],
    filter_groups: list[tuple],
    materials: dict,
    *,
    with_mimic: bool,
    header: str,
) -> str:
    out = ['<?xml version="1.0"?>', f"<!-- {header} -->"]
    out.append(f'<robot name="{name}" xmlns:drake="http://drake.mit.edu">')
    for mname, rgba in materials.items():
        out.append(f'  <material name="{mname}"><color rgba="{_v(rgba)}"/></material>')
    for link in links:
        out.append(_link_xml(link, link.material))
    for j in joints:
        out.append(_joint_xml(j, with_mimic))
    for j in joints:
        if j.axis is not None and j.actuated and not (with_mimic and j.mimic):
            out.append(_transmission_xml(j))
    for fname, link, xyz, rpy in frames:
        out.append(
            f'  <frame name="{fname}" link="{link}" xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>'
        )
    for gname, members, ignored in filter_groups:
        out.append(f'  <drake:collision_filter_group name="{gname}">')
        for m in members:
            out.append(f'    <drake:member link="{m}"/>')
        for ig in ignored:
            out.append(
                f"    <drake:ignored_collision_filter_group name={quoteattr(ig)}/>"
            )
        out.append("  </drake:collision_filter_group>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------
# Shadow Dexterous Hand E3M5, right.
# --------------------------------------------------------------------------
FINGER_RADIUS = 0.009  # m; the Shadow finger is ~18-20 mm wide
THUMB_RADIUS = 0.010
PI = math.pi
DEG = PI / 180.0

# (prefix, knuckle position in the palm frame, J4 axis)
FINGERS = [
    ("ff", (0.033, 0.0, 0.095), (0.0, -1.0, 0.0)),
    ("mf", (0.011, 0.0, 0.099), (0.0, -1.0, 0.0)),
    ("rf", (-0.011, 0.0, 0.095), (0.0, 1.0, 0.0)),
]


def _capsule_along_z(radius: float, z0: float, z1: float) -> Geom:
    """A capsule whose ends (including the caps) span z0..z1 on the link z axis."""
    length = max(z1 - z0 - 2 * radius, 1e-4)
    return Geom("capsule", (radius, length), (0.0, 0.0, 0.5 * (z0 + z1)))


def _finger_links(prefix: str) -> list[Link]:
    p = f"rh_{prefix}"
    knuckle = Link(
        f"{p}knuckle",
        0.008,
        (0, 0, 0),
        (2.6e-7, 2.6e-7, 3.2e-7),
        visuals=[Geom("cylinder", (0.007, 0.014), rpy=(0, PI / 2, 0))],
    )
    # Capsules end at the joint centres so neighbouring phalanges meet but do
    # not overlap more than their caps (the pairs are filtered anyway).
    proximal = Link(
        f"{p}proximal",
        0.030,
        (0, 0, 0.0225),
        (9.8e-6, 1.0e-5, 1.8e-6),
        collisions=[_capsule_along_z(FINGER_RADIUS, 0.0, 0.045)],
    )
    middle = Link(
        f"{p}middle",
        0.017,
        (0, 0, 0.0125),
        (2.6e-6, 2.7e-6, 8.7e-7),
        collisions=[_capsule_along_z(FINGER_RADIUS, 0.0, 0.025)],
    )
    distal = Link(
        f"{p}distal",
        0.012,
        (0, 0, 0.012),
        (9.4e-7, 1.1e-6, 5.3e-7),
        collisions=[_capsule_along_z(FINGER_RADIUS, 0.0, 0.026)],
    )
    for link in (proximal, middle, distal):
        link.material = "pad"
    knuckle.material = "metal"
    return [knuckle, proximal, middle, distal]


def _finger_joints(prefix: str, parent: str, xyz, rpy, j4_axis) -> list[Joint]:
    p = f"rh_{prefix}"
    P = prefix.upper()
    fl = dict(effort=2.0, velocity=2.0, damping=0.05, rotor_inertia=2e-4)
    return [
        Joint(
            f"rh_{P}J4",
            parent,
            f"{p}knuckle",
            xyz,
            rpy,
            j4_axis,
            -20 * DEG,
            20 * DEG,
            **fl,
        ),
        Joint(
            f"rh_{P}J3",
            f"{p}knuckle",
            f"{p}proximal",
            (0, 0, 0),
            (0, 0, 0),
            (1, 0, 0),
            -15 * DEG,
            90 * DEG,
            **fl,
        ),
        Joint(
            f"rh_{P}J2",
            f"{p}proximal",
            f"{p}middle",
            (0, 0, 0.045),
            (0, 0, 0),
            (1, 0, 0),
            0.0,
            90 * DEG,
            **fl,
        ),
        Joint(
            f"rh_{P}J1",
            f"{p}middle",
            f"{p}distal",
            (0, 0, 0.025),
            (0, 0, 0),
            (1, 0, 0),
            0.0,
            90 * DEG,
            mimic=f"rh_{P}J2",
            **fl,
        ),
    ]


def shadow_hand() -> tuple[list[Link], list[Joint], list[tuple], list[tuple]]:
    links: list[Link] = []
    joints: list[Joint] = []
    forearm = Link(
        "rh_forearm",
        3.0,
        (0, 0, 0.09),
        (0.0138, 0.0138, 0.00744),
        collisions=[
            Geom(
                "cylinder",
                (0.05, 0.17),
                (0, 0, 0.085),
                modulus=PALM_MODULUS,
                resolution=0.02,
            ),
        ],
    )
    forearm.material = "gray"
    wrist = Link(
        "rh_wrist",
        0.1,
        (0, 0, 0.029),
        (3.5e-5, 6.4e-5, 4.38e-5),
        visuals=[
            Geom("cylinder", (0.0135, 0.03), rpy=(PI / 2, PI / 2, 0)),
            Geom("box", (0.06, 0.018, 0.02), (0.0025, 0, 0.02)),
        ],
    )
    wrist.material = "metal"
    palm = Link(
        "rh_palm",
        0.3,
        (0, 0, 0.035),
        (3.581e-4, 5.287e-4, 1.91e-4),
        collisions=[
            # Main palm block; its front (palmar) face is at y = -0.012.
            Geom(
                "box",
                (0.064, 0.024, 0.084),
                (0.011, 0.0, 0.036),
                modulus=PALM_MODULUS,
                resolution=0.01,
            ),
            # Little-finger side of the palm below the metacarpal.
            Geom(
                "box",
                (0.020, 0.024, 0.036),
                (-0.030, 0.0, 0.007),
                modulus=PALM_MODULUS,
                resolution=0.01,
            ),
        ],
    )
    palm.material = "light"
    links += [forearm, wrist, palm]
    joints += [
        Joint(
            "rh_WRJ2",
            "rh_forearm",
            "rh_wrist",
            (0, -0.010, 0.21301),
            (0, 0, 0),
            (0, 1, 0),
            -30 * DEG,
            10 * DEG,
            effort=10.0,
            velocity=2.0,
            damping=0.5,
            rotor_inertia=2e-3,
        ),
        Joint(
            "rh_WRJ1",
            "rh_wrist",
            "rh_palm",
            (0, 0, 0.034),
            (0, 0, 0),
            (1, 0, 0),
            -40 * DEG,
            28 * DEG,
            effort=30.0,
            velocity=2.0,
            damping=0.5,
            rotor_inertia=2e-3,
        ),
    ]
    for prefix, xyz, axis in FINGERS:
        links += _finger_links(prefix)
        joints += _finger_joints(prefix, "rh_palm", xyz, (0, 0, 0), axis)
    # Little finger: the metacarpal (LFJ5) sits between the palm and knuckle.
    meta = Link(
        "rh_lfmetacarpal",
        0.030,
        (0.03174867647, 0, 0.02235294118),
        (1.45e-5, 1.638e-5, 4.272e-6),
        collisions=[
            Geom(
                "box",
                (0.018, 0.022, 0.040),
                (0.026986375, 0, 0.019),
                (0, 0.9599, 0),
                modulus=PALM_MODULUS,
                resolution=0.01,
            )
        ],
    )
    meta.material = "light"
    links.append(meta)
    joints.append(
        Joint(
            "rh_LFJ5",
            "rh_palm",
            "rh_lfmetacarpal",
            (-0.033, 0, 0.02071),
            (0, -0.9599, 0),
            (1, 0, 0),
            0.0,
            45 * DEG,
            effort=2.0,
            velocity=2.0,
            damping=0.05,
            rotor_inertia=2e-4,
        )
    )
    links += _finger_links("lf")
    joints += _finger_joints(
        "lf", "rh_lfmetacarpal", (0.05397275, 0, 0.03779463), (0, 0.9599, 0), (0, 1, 0)
    )
    # Thumb.
    thbase = Link(
        "rh_thbase",
        0.010,
        (0, 0, 0),
        (1.6e-7, 1.6e-7, 1.6e-7),
        visuals=[Geom("sphere", (0.011,))],
    )
    thbase.material = "metal"
    thproximal = Link(
        "rh_thproximal",
        0.040,
        (0, 0, 0.019),
        (1.36e-5, 1.36e-5, 3.13e-6),
        collisions=[_capsule_along_z(0.011, 0.0, 0.038)],
    )
    thhub = Link(
        "rh_thhub",
        0.005,
        (0, 0, 0),
        (1e-6, 1e-6, 3e-7),
        visuals=[Geom("sphere", (0.010,))],
    )
    thhub.material = "metal"
    thmiddle = Link(
        "rh_thmiddle",
        0.020,
        (0, 0, 0.016),
        (5.1e-6, 5.1e-6, 1.21e-6),
        collisions=[_capsule_along_z(THUMB_RADIUS, 0.0, 0.032)],
    )
    thdistal = Link(
        "rh_thdistal",
        0.016,
        (0, 0, 0.01375),
        (2.1e-6, 2.2e-6, 1.0e-6),
        collisions=[_capsule_along_z(THUMB_RADIUS, 0.0, 0.0275)],
    )
    for link in (thproximal, thmiddle, thdistal):
        link.material = "pad"
    links += [thbase, thproximal, thhub, thmiddle, thdistal]
    th = dict(velocity=4.0, damping=0.05, rotor_inertia=2e-4)
    joints += [
        Joint(
            "rh_THJ5",
            "rh_palm",
            "rh_thbase",
            (0.034, -0.00858, 0.029),
            (-PI / 4, 0, -PI / 2),
            (0, 0, -1),
            -60 * DEG,
            60 * DEG,
            effort=5.0,
            **th,
        ),
        Joint(
            "rh_THJ4",
            "rh_thbase",
            "rh_thproximal",
            (0, 0, 0),
            (0, 0, 0),
            (0, 1, 0),
            0.0,
            70 * DEG,
            effort=3.0,
            **th,
        ),
        Joint(
            "rh_THJ3",
            "rh_thproximal",
            "rh_thhub",
            (0, 0, 0.038),
            (0, 0, 0),
            (0, 1, 0),
            -12 * DEG,
            12 * DEG,
            effort=2.0,
            **th,
        ),
        Joint(
            "rh_THJ2",
            "rh_thhub",
            "rh_thmiddle",
            (0, 0, 0),
            (0, 0, 0),
            (1, 0, 0),
            -40 * DEG,
            40 * DEG,
            effort=2.0,
            **th,
        ),
        Joint(
            "rh_THJ1",
            "rh_thmiddle",
            "rh_thdistal",
            (0, 0, 0.032),
            (0, 0, 0),
            (1, 0, 0),
            -15 * DEG,
            90 * DEG,
            effort=1.0,
            **th,
        ),
    ]
    frames = [("rh_manipulator", "rh_palm", (0, 0, 0.05), (0, 0, 0))]
    for prefix in ("ff", "mf", "rf", "lf"):
        frames.append(
            (f"rh_{prefix}tip", f"rh_{prefix}distal", (0, 0, 0.026), (0, 0, 0))
        )
    frames.append(("rh_thtip", "rh_thdistal", (0, 0, 0.0275), (0, 0, 0)))
    # Collision filtering: the palm, forearm, wrist and the proximal segments
    # of every digit never touch each other (they share the palm); within a
    # digit the phalanges never touch each other. Different fingers, and the
    # thumb against the fingers, do collide, as on the real hand.
    base_group = [
        "rh_forearm",
        "rh_wrist",
        "rh_palm",
        "rh_lfmetacarpal",
        "rh_thbase",
        "rh_thproximal",
        "rh_thhub",
    ]
    base_group += [f"rh_{p}knuckle" for p in ("ff", "mf", "rf", "lf")]
    base_group += [f"rh_{p}proximal" for p in ("ff", "mf", "rf", "lf")]
    groups = [("group_palm", base_group, ["group_palm"])]
    for p in ("ff", "mf", "rf", "lf"):
        members = [f"rh_{p}proximal", f"rh_{p}middle", f"rh_{p}distal"]
        groups.append((f"group_{p}", members, [f"group_{p}"]))
    groups.append(
        ("group_th", ["rh_thproximal", "rh_thmiddle", "rh_thdistal"], ["group_th"])
    )
    return links, joints, frames, groups


HAND_MATERIALS = {
    "dark": (0.12, 0.12, 0.12, 1.0),
    # The palm and the little finger's metacarpal: light, as the real
    # hand's palm covers (and so that the dark fingers stand out on it).
    "light": (0.78, 0.78, 0.8, 1.0),
    "pad": (0.22, 0.22, 0.25, 1.0),
    "metal": (0.7, 0.7, 0.72, 1.0),
    "gray": (0.45, 0.45, 0.48, 1.0),
}


# --------------------------------------------------------------------------
# UR10e from its published DH parameters.
# --------------------------------------------------------------------------
UR10E_D = (0.1807, 0.0, 0.0, 0.17415, 0.11985, 0.11655)
UR10E_A = (0.0, -0.6127, -0.57155, 0.0, 0.0, 0.0)
UR10E_ALPHA = (PI / 2, 0.0, 0.0, PI / 2, -PI / 2, 0.0)
UR10E_MASS = (7.369, 13.051, 3.989, 2.1, 1.98, 0.615)
UR10E_EFFORT = (330.0, 330.0, 150.0, 56.0, 56.0, 56.0)
UR10E_VELOCITY = (2.0944, 2.0944, 3.1416, 3.1416, 3.1416, 3.1416)
UR10E_LIMIT = (2 * PI, 2 * PI, PI, 2 * PI, 2 * PI, 2 * PI)
UR10E_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
UR10E_LINKS = (
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
)


def _cyl_inertia(m: float, r: float, length: float, axis: int) -> tuple:
    i_ax = 0.5 * m * r * r
    i_tr = m * (3 * r * r + length * length) / 12.0
    return tuple(i_ax if k == axis else i_tr for k in range(3))


def ur10e() -> tuple[list[Link], list[Joint], list[tuple]]:
    """Link frame i is DH frame i-1 rotated by joint i: joint i turns about its
    own z axis and its origin, in link i-1, is Tz(d) Tx(a) Rx(alpha) of row i-1.
    """
    base = Link(
        "base_link",
        4.0,
        (0, 0, 0.05),
        _cyl_inertia(4.0, 0.08, 0.1, 2),
        collisions=[
            Geom("cylinder", (0.075, 0.1), (0, 0, 0.05), modulus=1e7, resolution=0.05)
        ],
    )
    base.material = "ur_dark"
    links = [base]
    joints = []
    parent = "base_link"
    # Collision/visual cylinders per link, in the link frame (a joint frame).
    shapes = [
        # Shoulder housing: link 1 is DH frame 0 (the base origin) turned by
        # joint 1; the housing sits at the shoulder height d1.
        [Geom("cylinder", (0.075, 0.18), (0, 0, UR10E_D[0]))],
        [
            Geom("cylinder", (0.06, 0.6127), (-0.30635, 0, 0.176), (0, PI / 2, 0)),
            Geom("cylinder", (0.075, 0.19), (0, 0, 0.095)),
        ],  # upper arm
        [
            Geom("cylinder", (0.046, 0.57155), (-0.285775, 0, 0.04), (0, PI / 2, 0)),
            Geom("cylinder", (0.06, 0.15), (0, 0, 0.06)),
        ],  # forearm
        [Geom("cylinder", (0.05, 0.12), (0, 0, 0))],  # wrist 1
        [Geom("cylinder", (0.048, 0.12), (0, 0, 0))],  # wrist 2
        [Geom("cylinder", (0.045, 0.05), (0, 0, -0.02))],  # wrist 3
    ]
    coms = [
        (0, 0, 0),
        (-0.30635, 0, 0.176),
        (-0.285775, 0, 0.04),
        (0, 0, 0),
        (0, 0, 0),
        (0, 0, -0.02),
    ]
    inert = [
        _cyl_inertia(UR10E_MASS[0], 0.075, 0.18, 2),
        _cyl_inertia(UR10E_MASS[1], 0.06, 0.6127, 0),
        _cyl_inertia(UR10E_MASS[2], 0.046, 0.57155, 0),
        _cyl_inertia(UR10E_MASS[3], 0.05, 0.12, 2),
        _cyl_inertia(UR10E_MASS[4], 0.048, 0.12, 2),
        _cyl_inertia(UR10E_MASS[5], 0.045, 0.05, 2),
    ]
    for i in range(6):
        for g in shapes[i]:
            g.modulus, g.resolution = 1e7, 0.05
        link = Link(
            UR10E_LINKS[i], UR10E_MASS[i], coms[i], inert[i], collisions=shapes[i]
        )
        link.material = "ur_blue" if i in (0, 1, 2) else "ur_dark"
        links.append(link)
        if i == 0:
            xyz, rpy = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        else:
            xyz = (UR10E_A[i - 1], 0.0, UR10E_D[i - 1])
            rpy = (UR10E_ALPHA[i - 1], 0.0, 0.0)
        joints.append(
            Joint(
                UR10E_JOINTS[i],
                parent,
                UR10E_LINKS[i],
                xyz,
                rpy,
                (0, 0, 1),
                -UR10E_LIMIT[i],
                UR10E_LIMIT[i],
                effort=UR10E_EFFORT[i],
                velocity=UR10E_VELOCITY[i],
                damping=0.0,
            )
        )
        parent = UR10E_LINKS[i]
    flange = Link(
        "flange",
        1e-3,
        (0, 0, 0),
        (1e-8, 1e-8, 1e-8),
        visuals=[Geom("cylinder", (0.032, 0.01), (0, 0, -0.005))],
    )
    flange.material = "ur_dark"
    links.append(flange)
    joints.append(
        Joint(
            "flange_fixed_joint",
            "wrist_3_link",
            "flange",
            (UR10E_A[5], 0.0, UR10E_D[5]),
            (UR10E_ALPHA[5], 0, 0),
        )
    )
    return links, joints, []


UR_MATERIALS = {"ur_blue": (0.49, 0.678, 0.8, 1.0), "ur_dark": (0.55, 0.57, 0.6, 1.0)}


def generate() -> dict[Path, str]:
    links, joints, frames, groups = shadow_hand()
    hdr = "Generated by tools/generate_models.py; do not edit by hand."
    files = {
        MODELS / "shadow_hand" / "shadow_hand_right.urdf": _urdf(
            "shadow_hand",
            links,
            joints,
            frames,
            groups,
            HAND_MATERIALS,
            with_mimic=False,
            header=hdr + " Independent J1/J2 (virtual replica).",
        ),
        MODELS / "shadow_hand" / "shadow_hand_right_coupled.urdf": _urdf(
            "shadow_hand",
            links,
            joints,
            frames,
            groups,
            HAND_MATERIALS,
            with_mimic=True,
            header=hdr + " Distal J1 mimics J2 as on the real hand (discrete plants).",
        ),
    }
    ur_links, ur_joints, ur_frames = ur10e()
    files[MODELS / "ur10e" / "ur10e.urdf"] = _urdf(
        "ur10e",
        ur_links,
        ur_joints,
        ur_frames,
        [],
        UR_MATERIALS,
        with_mimic=False,
        header=hdr + " UR10e from its DH parameters.",
    )
    return files


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--check",
        action="store_true",
        help="exit 1 if the committed files differ from the generated",
    )
    args = ap.parse_args(argv)
    stale = []
    for path, text in generate().items():
        if args.check:
            if not path.exists() or path.read_text() != text:
                stale.append(path)
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            print(f"wrote {path.relative_to(MODELS.parent)}")
    if stale:
        print("stale:", *stale, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
