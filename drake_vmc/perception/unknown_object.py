"""Perception: simulated depth cameras on the object on its support, the
point cloud they see, and one call from an object the system has never
seen to a validated grasp.

The published method set the primitive's size by hand and hard-coded the
approach; here both come from a camera. ``sense_object`` renders the object
on its support with Drake ``RgbdSensor`` depth cameras (RenderEngineVtk,
headless through EGL), adds a depth noise model (``DepthNoise``), turns
each view into a world-frame cloud with Drake's ``DepthImageToPointCloud``
and removes the support: the table and floor geometrically (the largest
horizontal planes, RANSAC), the test stands under a ball or a box (post,
cradle, pedestal: fixtures the scene knows) by their render label.
``grasp_unknown_object`` then fits a primitive to the cloud
(``fitting.fit_primitive``, which does not assume full coverage), chooses
the grasp, plans it on the fitted primitive and validates it with the hand
approaching the *fitted* pose (``ValidationScenario.primitive_pose``) while
the real object stays where it is.

Frames (the package key): W world, D a depth camera, O the real object,
P the fitted primitive.
"""

# No `from __future__ import annotations`: CameraConfig is loaded from YAML
# by yaml_load_typed, which reads its field types.

import dataclasses
import math
import time

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix

from drake_vmc.common.grasps import GraspParams, GraspType, resolve_grasp_type
from drake_vmc.common.primitives import (
    Cylinder,
    FlatBox,
    Primitive,
    Sphere,
)
from drake_vmc.objects.choice import (
    DEFAULT_STRATEGY,
    REHEARSALS,
    present_object,
    weights_for,
)
from drake_vmc.objects.fitting import (
    FitError,
    PrimitiveFit,
    fit_primitive,
)
from drake_vmc.objects.meshes import fit_mesh, sampled_rest
from drake_vmc.objects.orientation import nearest_symmetric_frame
from drake_vmc.objects.presentation import (
    presented_scenario,
)
from drake_vmc.perception.cameras import CameraConfig, NoGraspError
from drake_vmc.perception.cloud import SensedCloud, sense_object
from drake_vmc.perception.cloud_choice import cloud_candidates, pinched_from_top
from drake_vmc.perception.cloud_trials import first_reached
from drake_vmc.station.object_placement import (
    SUPPORT_SINK,
    hand_orientation,
    is_lying,
    place_object,
    support_fixture,
)
from drake_vmc.station.real_objects import (
    MeshObject,
    half_extents_W,
    lowest_point,
    make_object_model,
)
from drake_vmc.station.scenario import (
    ObjectSpec,
    PrimitiveSpec,
    SupportSpec,
    ValidationConfig,
    ValidationScenario,
)
from drake_vmc.station.verdict import GraspOutcome
from drake_vmc.vmc.placement import default_X_PH
from drake_vmc.vmc.plan import GraspPlan
from drake_vmc.vmc.planner_config import PlannerConfig

SNAP_TILT = 5.0


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector a onto unit vector b."""
    v = np.cross(a, b)
    s, c = np.linalg.norm(v), float(a @ b)
    if s < 1e-12:
        return np.eye(3)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]]) / s
    return np.eye(3) + s * K + (1 - c) * K @ K


def rest_on_support(prim: Primitive, z_support: float, max_gap: float = 0.02):
    """``prim`` (in W) standing on the support plane at ``z_support``: a
    cylinder's axis, when within SNAP_TILT of vertical, turned vertical,
    and the primitive extended down to the plane along it (within 10 degrees of
    vertical) when its lowest face ends less than ``max_gap`` above it: the
    points nearest the support were removed with it, and an object rests
    on its support."""
    if math.isnan(z_support) or isinstance(prim, Sphere):
        return prim
    R = prim.X_WP.rotation().matrix()
    c = prim.X_WP.translation()
    if isinstance(prim, Cylinder):
        k, half = 2, 0.5 * prim.length
    else:
        k = int(np.argmax(np.abs(R[2, :])))
        half = prim.half_extents()[k]
    a = R[:, k]
    if abs(a[2]) < math.cos(math.radians(10.0)):
        return prim
    # A cylinder standing on a flat support stands square to it: its axis
    # within SNAP_TILT of the plane's normal is turned onto it (a 0.4 degree
    # tilt of a noisy axis tilts the wrap's hand with it and dips its little
    # finger a millimetre towards the table; a box's faces are fitted from
    # the normals of its visible faces, and left as fitted).
    if isinstance(prim, Cylinder) and abs(a[2]) > math.cos(math.radians(SNAP_TILT)):
        up = np.array([0.0, 0.0, math.copysign(1.0, a[2])])
        R = _rotation_between(a, up) @ R
        a = R[:, k]
    down = -np.sign(a[2]) * a
    gap = (c + half * down)[2] - z_support
    R_WP = RotationMatrix(R)
    if not 0 < gap < max_gap:
        return dataclasses.replace(prim, X_WP=RigidTransform(R_WP, c))
    extra = gap / abs(down[2])
    X = RigidTransform(R_WP, c + 0.5 * extra * down)
    if isinstance(prim, Cylinder):
        return dataclasses.replace(prim, length=prim.length + extra, X_WP=X)
    size = list(prim.size)
    size[k] += extra
    return dataclasses.replace(prim, size=tuple(size), X_WP=X)


def _present_fit(
    prim: Primitive, grasp_type: GraspType, params, support_z: float, support_kind=""
):
    return present_for_grasp(
        rest_on_support(prim, support_z), grasp_type, params, support_kind
    )


def present_for_grasp(
    prim: Primitive, grasp_type: GraspType, params: GraspParams, support_kind=""
):
    """The fitted primitive ``prim`` (sizes and pose in W) in the frame of its
    symmetries nearest the grasp's canonical hand orientation
    (``orientation.nearest_symmetric_frame``; of a lying cylinder for a
    cylinder that lies, from the top for a box pinched from the top on its
    fixture of ``support_kind``, ``cloud_choice.pinched_from_top``): the
    one the arm is known to reach."""
    top = pinched_from_top(prim, support_kind)
    R_WH0 = hand_orientation(grasp_type, is_lying(prim, prim.X_WP), top).matrix()
    return nearest_symmetric_frame(prim, grasp_type, params, R_WH0)


@dataclasses.dataclass
class TruePlacement:
    """Where the unknown object really is (the simulation's truth)."""

    shape: object
    X_WO: RigidTransform
    support_kind: str
    # The fixture under it (``object_placement``'s: ``pieces()`` are its
    # shapes and poses), which the trial keeps whatever the fit.
    fixture: object
    # The object's spec for the trial (its pose is set there).
    object: ObjectSpec
    # The object itself when it is a primitive (None for a mesh).
    primitive: Primitive | None

    @property
    def support_pieces(self) -> list:
        """[(shape, X_WS)] of the fixture."""
        return self.fixture.pieces()

    def sense(
        self, camera: CameraConfig, *, look_at: np.ndarray | None = None
    ) -> SensedCloud:
        """``sense_object`` of this object on its support."""
        return sense_object(
            self.shape,
            self.X_WO,
            self.support_pieces,
            self.support_kind,
            camera,
            look_at=look_at,
        )


def true_placement(
    scenario: ValidationScenario, *, mesh_as_planned: bool = False
) -> TruePlacement:
    """The real object of ``scenario`` on its support, as the station puts
    it. A primitive object (``object.kind`` "primitive": the scenario's
    primitive, or a primitive kind with its sizes) stands where a grasp of
    its kind places it, at ``object.X_PO``; a mesh stands in its file's
    frame turned by ``object.X_PO``'s rotation at ``support.primitive_position``
    (shifted by its translation) on a table (unless the support kind is
    given), its lowest point on the support; with ``mesh_as_planned`` it
    stands where the station puts it for the scenario's primitive (at
    primitive · X_PO, on that grasp's support: how experiment E5 presents a
    mesh with its fitted primitive)."""

    config = scenario.validation
    spec = scenario.object
    if spec.kind == "mesh" and not mesh_as_planned:
        obj = MeshObject(path=spec.mesh, mass=spec.mass, collision=spec.mesh_collision)
        model = make_object_model(obj, density=config.object_density)
        kind = scenario.support.kind if scenario.support.kind != "auto" else "table"
        X = spec.get_X_PO()
        xy = np.asarray(scenario.support.primitive_position) + X.translation()[:2]
        R = X.rotation()
        top = scenario.support.height + X.translation()[2]
        p = np.array([xy[0], xy[1], top + lowest_point(model.shape, R) - SUPPORT_SINK])
        X_WO = RigidTransform(R, p)
        fixture = support_fixture(kind, half_extents_W(model.shape, R), p, top)
        return TruePlacement(model.shape, X_WO, kind, fixture, spec, None)
    primitive = scenario.make_primitive()
    obj = spec.make(primitive)
    if isinstance(obj, MeshObject):
        g = scenario.make_grasp_type()
        model = make_object_model(obj, density=config.object_density)
        at = dataclasses.replace(primitive, X_WP=RigidTransform())
        placed = place_object(
            scenario, at, g, default_X_PH(at, g, GraspParams.default(g)), model.shape
        )
        return TruePlacement(
            model.shape,
            placed.X_WO,
            placed.support_kind,
            placed.fixture,
            dataclasses.replace(spec, X_PO=Transform()),
            None,
        )
    g = resolve_grasp_type(obj, None)
    params = GraspParams.default(g)
    model = make_object_model(obj, density=config.object_density, mass=spec.mass)
    at = dataclasses.replace(obj, X_WP=RigidTransform())
    placed = place_object(
        dataclasses.replace(scenario, primitive=PrimitiveSpec.of(at), grasp_type=""),
        at,
        g,
        default_X_PH(at, g, params),
        model.shape,
    )
    ps = PrimitiveSpec.of(at)
    truth_spec = ObjectSpec(
        kind=ps.kind, radius=ps.radius, length=ps.length, size=ps.size, mass=spec.mass
    )
    return TruePlacement(
        model.shape,
        placed.X_WO,
        placed.support_kind,
        placed.fixture,
        truth_spec,
        dataclasses.replace(at, X_WP=placed.X_WO),
    )


@dataclasses.dataclass
class UnknownObjectGrasp:
    """Each stage of ``grasp_unknown_object``, inspectable."""

    cloud: SensedCloud
    fit: PrimitiveFit
    # The fitted primitive in W, as the grasp is planned and approached (a
    # box from the top: the hand then slid along its edge, thumb_pad_y).
    primitive: Primitive
    grasp_type: GraspType
    plan: GraspPlan
    outcome: GraspOutcome
    truth: TruePlacement
    # The fit against the truth: kind right, size (m), centre (m) and axis
    # (rad) errors (NaN where the truth has none: a mesh's axis).
    error: dict
    # Wall time of sensing (render + cloud) and of the fit (s).
    sense_wall_time: float
    fit_wall_time: float
    # Each graspable fit as a candidate, cheapest (the chosen) first
    # (``cloud_choice.cloud_candidates``), and the choice's wall time (s).
    candidates: list = dataclasses.field(default_factory=list)
    choice_wall_time: float = 0.0
    # The resting pose a mesh found on the table was in (index, up in M,
    # probability); None on the stands.
    rest: dict | None = None

    def to_dict(self) -> dict:
        return dict(
            success=self.outcome.success,
            reason=self.outcome.reason,
            grasp_type=self.grasp_type.value,
            fitted_primitive=primitive_summary(self.primitive),
            fit=self.fit.to_dict(),
            error_against_truth={k: _json(v) for k, v in self.error.items()},
            cloud_points=self.cloud.num_points,
            views=len(self.cloud.X_WD),
            sense_wall_s=self.sense_wall_time,
            fit_wall_s=self.fit_wall_time,
            choice_wall_s=self.choice_wall_time,
            candidates=[c.to_dict() for c in self.candidates],
            outcome=self.outcome.to_dict(),
            rest=self.rest,
        )


def _json(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, str):
        return v
    v = float(v)
    return v if math.isfinite(v) else None


def primitive_summary(prim: Primitive) -> dict:
    """Kind, sizes (m) and pose (translation, rotation matrix) of ``prim``."""
    d = dict(kind=prim.kind)
    if isinstance(prim, Cylinder):
        d.update(radius=prim.radius, length=prim.length)
    elif isinstance(prim, Sphere):
        d.update(radius=prim.radius)
    else:
        d.update(size=list(prim.size), half_thickness=prim.half_thickness)
    d["X_WP"] = dict(
        translation=prim.X_WP.translation().tolist(),
        rotation=prim.X_WP.rotation().matrix().tolist(),
    )
    return d


def fit_error(prim: Primitive, truth: TruePlacement) -> dict:
    """The fitted primitive against the truth: for a primitive object its
    kind, size (radius or half-thickness), centre and axis (cylinder axis,
    box thin axis; sign-free); for a mesh the centre against the object
    frame's origin is not meaningful, so the primitive fitted to the whole
    mesh surface (``mesh_grasp.fit_mesh``) is the truth. Where nothing
    graspable fits the whole mesh (a plate the camera's points of one
    rest do fit) there is no truth to compare with: the kind is wrong and
    the errors are NaN."""
    t = truth.primitive
    if t is None:
        try:
            full = fit_mesh(truth.object.mesh).primitive
        except FitError:
            return dict(
                kind_right=False,
                truth_kind="",
                size_m=math.nan,
                centre_m=math.nan,
                axis_rad=math.nan,
            )
        t = dataclasses.replace(full, X_WP=truth.X_WO @ full.X_WP)
    out = dict(kind_right=t.kind == prim.kind, truth_kind=t.kind)
    size = lambda p: p.half_thickness if isinstance(p, FlatBox) else p.radius  # noqa: E731
    out["size_m"] = abs(size(prim) - size(t)) if t.kind == prim.kind else math.nan
    out["centre_m"] = float(
        np.linalg.norm(prim.X_WP.translation() - t.X_WP.translation())
    )

    def axis(p):
        R = p.X_WP.rotation().matrix()
        if isinstance(p, Cylinder):
            return R[:, 2]
        if isinstance(p, FlatBox):
            return R[:, p.thin_axis]
        return None

    a, b = axis(prim), axis(t)
    out["axis_rad"] = (
        float(np.arccos(np.clip(abs(a @ b), 0.0, 1.0)))
        if a is not None and b is not None and t.kind == prim.kind
        else math.nan
    )
    return out


def grasp_unknown_object(
    scenario: ValidationScenario,
    camera: CameraConfig | None = None,
    *,
    meshcat=None,
    mesh_as_planned: bool = False,
    strategy: str = DEFAULT_STRATEGY,
    found_on_table: bool = False,
    look_at: np.ndarray | None = None,
) -> UnknownObjectGrasp:
    """Sense → fit → choose the grasp → plan (VMC) → approach → close →
    lift → hold, for the real object of ``scenario`` (``true_placement``);
    nothing of the object but the cameras' cloud reaches the planner.

    The fitted primitive is rested on the support plane (``rest_on_support``)
    and re-expressed in the frame of its symmetries nearest the grasp's
    canonical hand orientation (``present_for_grasp``); the grasp is planned
    on it, and the trial's hand approaches the fitted pose while the object
    stays where it is (``ValidationScenario.primitive_pose``, the object at
    X_PO = X_WP⁻¹·X_WO) on the fixture it stands on. The candidates are
    tried in turn until the arm reaches one (``cloud_trials.first_reached``; on the
    table, one whose rehearsal holds its own primitive, as
    ``choice.choose``'s); none reached is an ``unreachable`` outcome.
    ``choice_wall_time`` is the ranking's.
    Raises PerceptionError when the cameras see
    nothing of it or nothing graspable fits what they saw.
    ``mesh_as_planned``: see ``true_placement``. ``strategy`` "scored":
    every graspable fit of the cloud is a candidate and the cheapest is
    grasped (``cloud_choice.cloud_candidates``); "rules": the fit's choice.
    ``found_on_table``: the object lies on the plain table where it was
    found, the table in each plan as the fingers' support plane (the choice
    then scored). ``look_at``: where the cameras aim, a fixed point of the
    workspace (None: the object's centre, as a camera aimed at a stand).
    """
    camera = camera or CameraConfig()
    truth = true_placement(scenario, mesh_as_planned=mesh_as_planned)
    t0 = time.perf_counter()
    cloud = truth.sense(camera, look_at=look_at)
    t1 = time.perf_counter()
    fit = fit_cloud(cloud, camera, found_on_table)
    t2 = time.perf_counter()
    ranked = cloud_candidates(
        fit,
        cloud.points,
        cloud.normals,
        support_z=cloud.support_plane_z,
        support_kind=truth.support_kind,
        present=_present_fit,
        params=scenario.params,
        mass=scenario.object.mass,
        config=scenario.validation,
        strategy="scored" if found_on_table else strategy,
        planner=None if scenario.planner == PlannerConfig() else scenario.planner,
        found_on_table=found_on_table,
        weights=weights_for("table" if found_on_table else "stand"),
    )
    if not ranked:
        raise NoGraspError(
            f"the cameras saw {cloud.num_points} points of the object: no fit "
            f"could be planned ({fit.reason})"
        )
    t3 = time.perf_counter()
    best, outcome = first_reached(
        scenario,
        truth,
        ranked,
        meshcat,
        cloud.support_plane_z,
        REHEARSALS if found_on_table else 0,
    )
    g, prim, plan = best.grasp_type, best.prim, best.plan
    return UnknownObjectGrasp(
        cloud=cloud,
        fit=fit,
        primitive=prim,
        grasp_type=g,
        plan=plan,
        outcome=outcome,
        truth=truth,
        error=fit_error(prim, truth),
        sense_wall_time=t1 - t0,
        fit_wall_time=t2 - t1,
        candidates=ranked,
        choice_wall_time=t3 - t2,
    )


def fit_cloud(cloud, camera: CameraConfig, found_on_table: bool) -> PrimitiveFit:
    """The cloud's ``fit_primitive``, as the pipeline fits it (``camera``'s
    seed; one view). Where nothing graspable fits it, a
    NoGraspError saying what the cameras saw, except on the table, where
    the tip pinch takes the points' box graspable fit or not
    (``cloud_choice``): a fit of no kind, with every shape's report."""
    try:
        return fit_primitive(
            cloud.points, normals=cloud.normals, seed=camera.seed, one_view=True
        )
    except FitError as e:
        lo, hi = cloud.points.min(axis=0), cloud.points.max(axis=0)
        why = (
            f"the cameras saw {cloud.num_points} points of the object, spanning "
            f"{np.round((hi - lo) * 100, 1).tolist()} cm: {e}"
        )
        if not found_on_table:
            raise NoGraspError(why) from None
        return PrimitiveFit("", None, e.fits, "", why)


def mesh_scenario(
    path: str, *, mass: float | None = None, config=None, strategy=DEFAULT_STRATEGY
) -> ValidationScenario:
    """The world of an unknown mesh as experiment E5 lays it out: the mesh in
    its resting pose on the fixture its presentation asks
    (``choice.present_object``, from the whole mesh: the simulated
    world's truth, never seen by the planner), for ``grasp_unknown_object``
    with ``mesh_as_planned`` (``grasp_unknown_mesh``)."""
    shown = present_object(path, mass=mass, strategy=strategy)
    return presented_scenario(path, shown, mass=mass, config=config)


def table_scenario(
    path: str, *, mass: float | None = None, seed: int = 0, config=None
) -> tuple[ValidationScenario, dict]:
    """(the world of a mesh found on a plain table, its rest): the mesh in
    the resting pose ``seed`` draws with the poses' probabilities
    (``meshes.sampled_rest``), at the table's ``primitive_position``, its
    lowest point on the table; the rest's index, up (in M) and
    probability."""
    k, up, prob = sampled_rest(str(path), seed)
    R_WM = RotationMatrix.MakeFromOneVector(np.asarray(up, dtype=float), 2).inverse()
    scenario = ValidationScenario(
        object=ObjectSpec(
            kind="mesh", mesh=str(path), mass=mass, X_PO=Transform(RigidTransform(R_WM))
        ),
        support=SupportSpec(kind="table"),
        validation=config or ValidationConfig(),
    )
    return scenario, dict(index=k, up_M=np.asarray(up).tolist(), probability=prob)


def workspace_point(support: SupportSpec) -> np.ndarray:
    """Where a fixed camera aims: the middle of the workspace on the table
    (``support.primitive_position`` at its height), not the object, whose
    place it does not know."""
    xy = support.primitive_position
    return np.array([xy[0], xy[1], support.height])


def grasp_unknown_mesh(
    path: str,
    camera: CameraConfig | None = None,
    *,
    mass: float | None = None,
    meshcat=None,
    strategy: str = DEFAULT_STRATEGY,
    disposition: str = "stand",
    seed: int = 0,
) -> UnknownObjectGrasp:
    """``grasp_unknown_object`` of the mesh at ``path`` laid out as E5 lays
    it out (``mesh_scenario``): the one camera pipeline of ``drake-vmc auto
    --object-mesh`` and the camera benchmark. ``disposition`` "table": the
    mesh found on a plain table in the resting pose ``seed`` draws
    (``table_scenario``), seen by cameras aimed at the workspace
    (``workspace_point``), its grasp chosen among the table's
    (``found_on_table``); the rest is in the result's ``rest``."""
    if disposition == "table":
        scenario, rest = table_scenario(path, mass=mass, seed=seed)
        got = grasp_unknown_object(
            scenario,
            camera,
            meshcat=meshcat,
            found_on_table=True,
            look_at=workspace_point(scenario.support),
        )
        got.rest = rest
        return got
    if disposition != "stand":
        raise ValueError(
            f"grasp_unknown_mesh: disposition must be stand or table, got "
            f"{disposition!r}"
        )
    return grasp_unknown_object(
        mesh_scenario(path, mass=mass, strategy=strategy),
        camera,
        meshcat=meshcat,
        mesh_as_planned=True,
        strategy=strategy,
    )
