"""Grasp types, the primitive each is planned on, and the parameters of
their virtual mechanisms (Table I)."""

# No `from __future__ import annotations`: yaml_load_typed and
# yaml_dump_typed read the field types, which must not be strings.
import dataclasses
import enum
import math

from drake_vmc.common.checks import YamlLoadable, check_numeric_fields


class GraspType(enum.Enum):
    """The grasp paired with each primitive (cylinder, sphere, flat box),
    and the tip pinch: a grasp of ours, not of the published method."""

    MEDIUM_WRAP = "medium_wrap"
    POWER_SPHERE = "power_sphere"
    LATERAL_PINCH = "lateral_pinch"
    # The index and middle fingertips against the thumb tip, from above,
    # across a box's narrow horizontal width: for a low box found lying
    # on a table, whose sides the wrap's thumb and the lateral pinch's
    # index cannot reach past the table (``GraspParams.default``).
    TIP_PINCH = "tip_pinch"

    @classmethod
    def parse(cls, value: "GraspType | str") -> "GraspType":
        if isinstance(value, GraspType):
            return value
        text = str(value).strip().lower().replace("-", "_")
        for g in cls:
            if text in (g.value, g.name.lower()):
                return g
        allowed = ", ".join(g.value for g in cls)
        raise ValueError(f"grasp_type {value!r} is not one of: {allowed}")


# The one pairing table (the published method): primitive kind -> its grasp.
GRASP_FOR_PRIMITIVE: dict[str, GraspType] = {
    "cylinder": GraspType.MEDIUM_WRAP,
    "sphere": GraspType.POWER_SPHERE,
    "box": GraspType.LATERAL_PINCH,
}
PRIMITIVE_FOR_GRASP: dict[GraspType, str] = {
    **{g: kind for kind, g in GRASP_FOR_PRIMITIVE.items()},
    GraspType.TIP_PINCH: "box",
}
# The published method's grasps (the experiments' default).
PUBLISHED_GRASPS: tuple[GraspType, ...] = tuple(GRASP_FOR_PRIMITIVE.values())


def resolve_grasp_type(primitive, grasp_type: GraspType | str | None) -> GraspType:
    """``grasp_type`` parsed, or the primitive's pairing when None; raises
    ValueError when the grasp is not planned on that kind of primitive."""
    kind = getattr(primitive, "kind", None)
    if kind not in GRASP_FOR_PRIMITIVE:
        raise ValueError(
            "primitive must be a Cylinder, Sphere or FlatBox, got "
            f"{type(primitive).__name__}"
        )
    if grasp_type is None or grasp_type == "":
        return GRASP_FOR_PRIMITIVE[kind]
    g = GraspType.parse(grasp_type)
    if PRIMITIVE_FOR_GRASP[g] != kind:
        names = {"cylinder": "Cylinder", "sphere": "Sphere", "box": "FlatBox"}
        raise ValueError(
            f"grasp_type {g.value} is planned on a "
            f"{names[PRIMITIVE_FOR_GRASP[g]]}, not a {type(primitive).__name__}"
        )
    return g


@dataclasses.dataclass(kw_only=True)
class GraspParams(YamlLoadable):
    """Parameters of one grasp's virtual mechanism; SI units throughout.

    The first nine fields are Table I of the published work; the rest are the
    grasp-specific elements of its reference implementation (VMRobotControl.jl)
    and the choices this package makes explicit. Load from YAML with
    ``GraspParams.load(path, defaults=GraspParams.default(g))`` (the fields
    given override that grasp's Table I row; a map such as ``preshape``
    replaces the default one).
    """

    # Eq. (2) repulsive spring stiffness of the virtual object (N/m), > 0.
    k_s: float = 5.0
    # Eq. (3) maximum repulsive damping (N·s/m), >= 0.
    c_max: float = 5.0
    # Eq. (3) damping inflation of the primitive (-), >= 1.
    gamma: float = 1.05
    # Eq. (4) base interface stiffness (N/m), > 0.
    k0: float = 0.05
    # Eq. (4) finger ordering factor (-), > 0 (1: all fingers alike).
    alpha: float = 1.5
    # Eq. (4) phalanx ordering factor (-), > 0 (< 1: proximal softer).
    beta: float = 0.5
    # Eq. (5) constant interface damping (N·s/m), >= 0.
    c0: float = 0.05
    # Eq. (5) distance-dependent interface damping (N·s/m), >= 0.
    c1: float = 0.1
    # Eq. (5) distance at which the exponential damping is 20 % of c1 (m), > 0.
    d: float = 0.01

    # Designed squeeze depth (m), in [0, 0.03]: the virtual pads end this deep
    # inside the primitive surface; on the position-controlled hand the depth
    # becomes grip force (joint stiffness x the angle the finger is held short)
    # and is the margin for an object smaller than the primitive. See
    # ``default`` for each grasp's.
    squeeze_depth: float = 0.015
    # Mass of every sliding terminal (kg), > 0.
    terminal_mass: float = 0.01
    # Damping of a terminal's sliding along the surface (N·s/m), >= 0
    # (cylinder prismatic damper 0.1, box prismatic damper 0.05).
    terminal_damping: float = 0.1
    # Cylinder: spring pulling a terminal back to its start along the axis
    # (N/m), >= 0.
    axial_spring: float = 0.1
    # Sphere and box: spring pulling each terminal back to its start along
    # the surface (N/m), >= 0 (the cylinder's slider has axial_spring). On a
    # flat face the thumb's terminals are otherwise free to slide anywhere:
    # the lateral pinch uses 0.01 so that its equilibrium is unique (the
    # settled plan then does not depend on the integration step).
    anchor_spring: float = 0.0
    # During the settling every terminal is also held where the closure left
    # it by a spring of this stiffness (N/m), >= 0. The power sphere needs
    # one: its terminals slide freely on the ball and its wrist is free, so
    # its potential energy has flat directions (the thumb rolls on the
    # ball); the hold makes the settled grasp unique and keeps it the one
    # the closure chose. (An anchor to the terminals' start, as the
    # pinch's, also makes it unique but pulls the fingers back.)
    settle_hold_spring: float = 0.0
    # Box: terminals are kept this far inside the face edges (m), >= 0.
    edge_margin: float = 0.015
    # Box: stiffness of the dead-zone springs at the edge margins (N/m), >= 0.
    edge_spring: float = 1.0
    # Extra damper on the thumb middle phalanx (N·s/m), >= 0.
    thumb_middle_damping: float = 10.0
    # Wrist joint springs towards 0 (N·m/rad), >= 0 (0: free wrist).
    wrist_stiffness: float = 0.01
    # Power sphere: J4 springs keeping the fingers spread (N·m/rad), >= 0.
    spread_stiffness: float = 0.0
    # Power sphere: spread angle the J4 springs pull to (rad), in [0, 0.35].
    spread_angle: float = 0.2
    # Lateral pinch: index extremity terminals to the face corners (N/m), >= 0.
    corner_stiffness: float = 0.0
    # Lateral pinch: damping of the corner ties (N·s/m), >= 0.
    corner_damping: float = 0.0
    # Posture springs to the preshape on the joints of fingers the grasp does
    # not use (lateral pinch: middle, ring, little), which no other element
    # drives; without them they drift with the hand's inertial coupling
    # (N·m/rad), >= 0.
    idle_finger_stiffness: float = 1e-3
    # A spring between each finger's distal joints J1 and J2, pulling them
    # to equal angles (N·m/rad), >= 0; 0 (the published grasps): the
    # replica's J1 and J2 are independent, as the reference's. The real
    # hand drives them together (J0 = J1 + J2, ``robots.coupled_reference``
    # gives each half), so a plan that ends with J1 and J2 apart puts the
    # real fingertip elsewhere: the tip pinch's plans end with J1 at 0 and
    # J2 near 0.5, which on the real hand lifts its pads about 1 cm and
    # stops them 5-7 mm short of the sides. See ``_tip_pinch``.
    distal_coupling_stiffness: float = 0.0
    # Joint limits as ReLU dead-zone springs (N·m/rad), > 0.
    joint_limit_stiffness: float = 0.01
    # Viscous damping on every virtual joint (N·m·s/rad), >= 0.
    joint_damping: float = 2e-5
    # Initial joint positions (rad) by joint name; unnamed joints start at 0.
    preshape: dict[str, float] = dataclasses.field(
        default_factory=lambda: {"rh_THJ4": 1.2}
    )

    def __post_init__(self):
        positive = {
            "k_s",
            "k0",
            "alpha",
            "beta",
            "d",
            "terminal_mass",
            "joint_limit_stiffness",
        }
        fields = {f.name for f in dataclasses.fields(self)} - {"preshape"}
        check_numeric_fields(self, zero_ok=fields - positive, skip=("preshape",))
        if self.gamma < 1:
            raise ValueError(f"GraspParams.gamma must be >= 1, got {self.gamma!r}")
        if self.squeeze_depth > 0.03:
            raise ValueError(
                f"GraspParams.squeeze_depth must be in [0, 0.03] m, "
                f"got {self.squeeze_depth!r}"
            )
        if self.spread_angle > 0.35:
            raise ValueError(
                f"GraspParams.spread_angle must be in [0, 0.35] rad, "
                f"got {self.spread_angle!r}"
            )
        from drake_vmc.common.robots import HAND_JOINT_NAMES

        for name, q in dict(self.preshape).items():
            if name not in HAND_JOINT_NAMES:
                raise ValueError(
                    f"GraspParams.preshape names unknown joint {name!r}; "
                    "use Shadow names such as rh_THJ4"
                )
            if not math.isfinite(float(q)):
                raise ValueError(f"GraspParams.preshape[{name!r}] is not finite")

    @property
    def tau(self) -> float:
        """Eq. (5) decay length τ = −d / ln 0.2 (m)."""
        return -self.d / math.log(0.2)

    @classmethod
    def default(cls, grasp_type: GraspType | str) -> "GraspParams":
        """Table I of the published work plus the reference's extras.

        Squeeze depths (our choice): the grip margin of a position-controlled
        hand, which has only the plan's squeeze as margin for an object
        smaller than planned, chosen as the smallest depth at which each
        middle plan holds the published object sizes within 1 cm of it
        (deeper presses harder for no more objects held): 15 mm for the
        wrap and the sphere, 22 mm for the pinch (on thin boxes the
        rest-length floor, ``virtual_object.rest_lengths``, caps it).
        """
        g = GraspType.parse(grasp_type)
        if g is GraspType.MEDIUM_WRAP:
            # THJ5 = 0.6 turns the thumb's flexion plane towards the
            # cylinder; at 0 the thumb ends on its THJ1 limit 7 mm short.
            return cls(
                k_s=5.0,
                c_max=5.0,
                k0=0.05,
                alpha=1.5,
                beta=0.5,
                c0=0.05,
                c1=0.1,
                d=0.01,
                thumb_middle_damping=10.0,
                wrist_stiffness=0.01,
                terminal_damping=0.1,
                preshape={"rh_THJ4": 1.2, "rh_THJ5": 0.6},
                squeeze_depth=0.015,
            )
        if g is GraspType.POWER_SPHERE:
            return cls(
                k_s=5.0,
                c_max=5.0,
                k0=0.05,
                alpha=1.0,
                beta=0.1,
                c0=0.15,
                c1=0.2,
                d=0.01,
                thumb_middle_damping=5.0,
                wrist_stiffness=0.0,
                spread_stiffness=1e-3,
                terminal_damping=0.0,
                settle_hold_spring=1e-3,
                squeeze_depth=0.015,
            )
        if g is GraspType.TIP_PINCH:
            return cls._tip_pinch()
        # Lateral pinch. Preshape THJ2 = -0.2, the rest 0: the reference's
        # THJ4 = 1.2 points the thumb down past the box, and swinging up it
        # strikes a supported box from below (seen in validation); from 0 the
        # thumb starts beside the outer face, but its tip is 1.3 mm inside a
        # 4 cm box; bent back 0.2 rad it clears every planning size, and the
        # plans end in the same grasps (thumb joints within 0.01 rad).
        return cls(
            k_s=5.0,
            c_max=5.0,
            k0=0.1,
            alpha=1.0,
            beta=1.0,
            c0=0.05,
            c1=0.1,
            d=0.005,
            thumb_middle_damping=0.0,
            wrist_stiffness=0.01,
            corner_stiffness=0.1,
            corner_damping=0.05,
            terminal_damping=0.05,
            anchor_spring=0.01,
            preshape={"rh_THJ2": -0.2},
            squeeze_depth=0.022,
        )

    @classmethod
    def _tip_pinch(cls) -> "GraspParams":
        """The tip pinch (ours; no published row): the lateral pinch's
        springs on the three pads it uses (α = β = 1: no finger is meant
        to close first), its box elements (edge margins, anchor springs),
        and the thumb's terminal tied opposite the fingers' (the corner
        tie's stiffness and damping, ``VirtualInterface``), five times the
        interface spring so that the thumb swings to it.
        Preshape: index and middle bent down at the knuckle (J3 0.9, J2
        0.3, J1 0.2), the thumb opposed (THJ4 1.2) and swung back (THJ5
        -0.3), which opens the tips 10 cm apart along the fingers, room
        for a 7 cm box and the approach; ring and little fingers curled
        out of the way, held there by the idle-finger springs. Squeeze
        2 cm, deeper than the published grasps' 1.5: the pads close on
        what they meet of a piece whose side is not its box's, and the
        depth is the margin for a side narrower than the box
        (``squeeze_depth``); deeper still, their push slides the piece in
        the fingers as it is lifted."""
        curled = {"J3": 1.4, "J2": 1.5, "J1": 1.5}
        down = {"J3": 0.9, "J2": 0.3, "J1": 0.2}
        preshape = {f"rh_{f}{j}": q for f in ("FF", "MF") for j, q in down.items()}
        preshape |= {f"rh_{f}{j}": q for f in ("RF", "LF") for j, q in curled.items()}
        preshape |= {"rh_THJ4": 1.2, "rh_THJ5": -0.3}
        return cls.default(GraspType.LATERAL_PINCH).replace(
            corner_stiffness=0.5,
            idle_finger_stiffness=0.01,
            distal_coupling_stiffness=0.01,
            preshape=preshape,
            squeeze_depth=0.02,
        )

    def replace(self, **changes) -> "GraspParams":
        return dataclasses.replace(self, **changes)
