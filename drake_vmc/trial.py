"""The trial runner: builds a station, simulates approach, closure, lift and
hold, records the signals and judges them (``verdict.judge``).

Frames (the package key): W world, C the palm, P the primitive, O the real
object.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.common.schema import Transform
from pydrake.geometry import Cylinder as CylinderShape
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, DiagramBuilder, EventStatus
from pydrake.systems.primitives import LogVectorOutput

from drake_vmc.objects import MeshObject, RealObject, lowest_point
from drake_vmc.plan import GraspPlan
from drake_vmc.planner import planner_divergence
from drake_vmc.primitives import Cylinder, FlatBox, Sphere, as_rigid_transform
from drake_vmc.scenario import (
    ObjectSpec,
    PrimitiveSpec,
    SupportSpec,
    ValidationConfig,
    ValidationScenario,
)
from drake_vmc.station import Station, build_station
from drake_vmc.verdict import (
    DIGITS,
    Criterion,
    GraspOutcome,
    Reason,
    TrialSignals,
    judge,
    slip_of,
)

# The plant state is logged this often (s): the slip is measured on these
# samples.
LOG_PERIOD = 0.05


def _object_body(station: Station):
    return station.plant.GetBodyByName("object")


def _digit_of(name: str) -> str | None:
    for digit in ("ff", "mf", "rf", "lf", "th"):
        if f"rh_{digit}" in name:
            return digit
    if "palm" in name or "lfmetacarpal" in name:
        return "palm"
    return None


def _contact_summary(station: Station, plant_context):
    plant = station.plant
    results = plant.get_contact_results_output_port().Eval(plant_context)
    inspector = plant.get_geometry_query_input_port().Eval(plant_context).inspector()
    obj_geoms = set(plant.GetCollisionGeometriesForBody(_object_body(station)))
    counts = {d: 0 for d in DIGITS}
    grip = 0.0
    touching_support = False
    n_hydro = n_point = 0
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        s = info.contact_surface()
        a, b = s.id_M(), s.id_N()
        if a not in obj_geoms and b not in obj_geoms:
            continue
        other = b if a in obj_geoms else a
        if other in station.support_ids:
            touching_support = True
            continue
        n_hydro += 1
        d = _digit_of(inspector.GetName(other))
        if d is not None:
            counts[d] += 1
        grip += float(np.linalg.norm(info.F_Ac_W().translational()))
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        a, b = info.point_pair().id_A, info.point_pair().id_B
        if a in obj_geoms or b in obj_geoms:
            other = b if a in obj_geoms else a
            if other in station.support_ids:
                touching_support = True
            else:
                n_point += 1
    return counts, grip, touching_support, n_hydro, n_point


def _approach_overlap(station: Station, plant_context) -> float:
    """Deepest penetration (m) between the hand's geometry and the object."""
    plant = station.plant
    query = plant.get_geometry_query_input_port().Eval(plant_context)
    obj = set(plant.GetCollisionGeometriesForBody(_object_body(station)))
    hand = set()
    for b in plant.GetBodyIndices(station.hand):
        hand.update(plant.GetCollisionGeometriesForBody(plant.get_body(b)))
    depth = 0.0
    for pair in query.ComputePointPairPenetration():
        if (pair.id_A in obj and pair.id_B in hand) or (
            pair.id_B in obj and pair.id_A in hand
        ):
            depth = max(depth, pair.depth)
    return depth


def _tilt_deg(station: Station, R_WO: RotationMatrix) -> float:
    R0 = station.X_WO0.rotation()
    if isinstance(station.object_model.shape, CylinderShape):
        a0, a1 = R0.matrix()[:, 2], R_WO.matrix()[:, 2]
        return float(np.degrees(np.arccos(np.clip(abs(a0 @ a1), -1, 1))))
    R = R0.inverse() @ R_WO
    return float(np.degrees(R.ToAngleAxis().angle()))


def _monitor(station: Station, root, root_context: Context):
    """Fails the simulation when the online planner diverges (the plant's
    own failures raise from the Simulator by themselves)."""
    if not station.diagram.HasSubsystemNamed("planner"):
        return None
    describe = planner_divergence(
        station.diagram.GetSubsystemByName("planner"), root_context
    )

    def monitor(context: Context) -> EventStatus:
        what = describe()
        if what is not None:
            return EventStatus.Failed(root, f"online planner: {what}")
        return EventStatus.DidNothing()

    return monitor


def run_trial(
    scenario: ValidationScenario,
    *,
    plan: GraspPlan | None = None,
    meshcat: Meshcat | None = None,
    extend=None,
) -> GraspOutcome:
    """Runs one trial of ``scenario``: approach pose, close, lift, hold; and
    judges it.

    The arm holds the hand at the planned approach pose while the object
    settles on its support, the hand tracks its references over the close
    time, the arm lifts the object by ``lift_height`` in ``lift_time`` and
    holds it for ``hold_time``. A hand that at its approach pose already
    enters the object deeper than ``approach_tolerance`` fails at once
    ("approach_collision"); physics that fails (or an online planner that
    diverges) is "diverged" with the simulator's message. ``plan`` and
    ``extend`` are passed to ``station.build_station``.
    """
    config: ValidationConfig = scenario.validation
    wall0 = time.perf_counter()
    station = build_station(scenario, meshcat, plan=plan, extend=extend)
    plan = station.plan
    plant = station.plant
    builder = DiagramBuilder()
    sd = builder.AddNamedSystem("station", station.diagram)
    logger = LogVectorOutput(sd.GetOutputPort("plant_state"), builder, LOG_PERIOD)
    root = builder.Build()
    simulator = Simulator(root)
    ctx = simulator.get_mutable_context()
    monitor = _monitor(station, root, ctx)
    if monitor is not None:
        simulator.set_monitor(monitor)
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    simulator.Initialize()
    overlap = _approach_overlap(station, pctx)
    plan_wall = plan.wall_time if plan is not None else 0.0

    def failed(reason: Reason, sim_time: float, detail: str = "") -> GraspOutcome:
        return GraspOutcome(
            success=False,
            reason=reason,
            slip=0.0 if reason is Reason.APPROACH_COLLISION else float("nan"),
            tilt_deg=0.0,
            lift=0.0,
            contacts={d: 0 for d in DIGITS},
            grip_force=0.0,
            hydroelastic_contacts=0,
            point_contacts=0,
            object_mass=station.object_model.mass,
            sim_time=sim_time,
            wall_time=time.perf_counter() - wall0,
            plan_wall_time=plan_wall,
            approach_overlap=overlap,
            detail=detail,
        )

    if overlap > config.approach_tolerance:
        return failed(Reason.APPROACH_COLLISION, 0.0)
    if meshcat is not None:
        meshcat.StartRecording(set_visualizations_while_recording=False)
    try:
        simulator.AdvanceTo(station.phases.end)
    except RuntimeError as e:
        # A NaN pose, a contact solver that gives up or a diverging online
        # planner: the trial has no verdict from physics; record it as
        # failed, with the message.
        t_fail = ctx.get_time()
        return failed(Reason.DIVERGED, t_fail, f"at t = {t_fail:.3f} s: {e}")
    finally:
        if meshcat is not None:
            meshcat.StopRecording()
            meshcat.PublishRecording()
    contacts = _contact_summary(station, pctx)
    signals, X_WO = _signals(station, logger.FindLog(ctx), pctx, contacts)
    reason = judge(
        signals,
        Criterion(
            lift_height=config.lift_height,
            slip_bound=config.slip_bound,
            clearance=config.clearance,
        ),
    )
    counts, grip, _, n_hydro, n_point = contacts
    return GraspOutcome(
        success=reason is Reason.HELD,
        reason=reason,
        slip=slip_of(signals),
        tilt_deg=_tilt_deg(station, X_WO.rotation()),
        lift=signals.lift,
        contacts=counts,
        grip_force=grip,
        hydroelastic_contacts=n_hydro,
        point_contacts=n_point,
        object_mass=station.object_model.mass,
        sim_time=station.phases.end,
        wall_time=time.perf_counter() - wall0,
        plan_wall_time=plan_wall,
        approach_overlap=overlap,
        slip_history=signals.slip_history,
    )


def _signals(
    station: Station, log, plant_context, contacts
) -> tuple[TrialSignals, RigidTransform]:
    """The recorded signals: the object relative to the palm over the hold
    (forward kinematics of the logged plant states), the lift, the support
    contact at the end (``contacts``: ``_contact_summary`` there)."""
    plant = station.plant
    body, palm = _object_body(station), plant.GetBodyByName("rh_palm")
    fk = plant.CreateDefaultContext()
    times, data = log.sample_times(), log.data()
    keep = times >= station.phases.hold - 1e-6
    p_CO = []
    for x in data[:, keep].T:
        plant.SetPositionsAndVelocities(fk, x)
        X_WC = plant.EvalBodyPoseInWorld(fk, palm)
        X_WO = plant.EvalBodyPoseInWorld(fk, body)
        p_CO.append((X_WC.inverse() @ X_WO).translation())
    p_CO = np.array(p_CO).reshape(-1, 3)
    X_WO = plant.EvalBodyPoseInWorld(plant_context, body)
    _, _, touching, n_hydro, n_point = contacts
    lowest = lowest_point(station.object_model.shape, X_WO.rotation())
    signals = TrialSignals(
        hold_times=times[keep][1:],
        slip_history=p_CO[1:] - p_CO[0] if len(p_CO) else np.zeros((0, 3)),
        lift=float(X_WO.translation()[2] - station.X_WO0.translation()[2]),
        height_above_support=float(
            X_WO.translation()[2] - lowest - station.support_top
        ),
        touching_support=touching,
        hand_contacts=n_hydro + n_point,
    )
    return signals, X_WO


def object_spec(
    obj: RealObject | None,
    X_PO: RigidTransform | None = None,
    mass: float | None = None,
) -> ObjectSpec:
    """The ObjectSpec of a real object given in Python (None: the primitive)."""
    X = Transform(
        RigidTransform() if X_PO is None else as_rigid_transform(X_PO, "X_PO")
    )
    if obj is None:
        return ObjectSpec(kind="primitive", mass=mass, X_PO=X)
    if isinstance(obj, MeshObject):
        return ObjectSpec(kind="mesh", mesh=str(obj.path), mass=obj.mass, X_PO=X)
    if not isinstance(obj, (Cylinder, Sphere, FlatBox)):
        raise ValueError(
            f"obj must be a Cylinder, Sphere, FlatBox or MeshObject, got "
            f"{type(obj).__name__}"
        )
    spec = PrimitiveSpec.of(obj)
    return ObjectSpec(
        kind=spec.kind,
        radius=spec.radius,
        length=spec.length,
        size=spec.size,
        mass=mass,
        X_PO=X,
    )


def validate_grasp(
    plan: GraspPlan,
    obj: RealObject | None = None,
    *,
    X_PO: RigidTransform | None = None,
    config: ValidationConfig | None = None,
    support: SupportSpec | None = None,
    object_mass: float | None = None,
    meshcat: Meshcat | None = None,
    online: bool = False,
    extend=None,
) -> GraspOutcome:
    """Validates ``plan`` on the real object ``obj`` (None: the plan's
    primitive) at pose error ``X_PO``: ``run_trial`` of the scenario these
    make. ``online=True`` streams the references from the planner diagram
    in real time instead of replaying the plan."""
    scenario = ValidationScenario(
        primitive=PrimitiveSpec.of(plan.primitive),
        grasp_type=plan.grasp_type.value,
        params=plan.params,
        object=object_spec(obj, X_PO, object_mass),
        support=support or SupportSpec(),
        hand_reference="online" if online else "plan",
        validation=config or ValidationConfig(),
    )
    return run_trial(scenario, plan=plan, meshcat=meshcat, extend=extend)
