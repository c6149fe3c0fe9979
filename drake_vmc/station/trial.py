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

from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere, as_rigid_transform
from drake_vmc.station.arm_ik import UnreachableError
from drake_vmc.station.contact_sensor import contacts_with, digit_of
from drake_vmc.station.real_objects import MeshObject, RealObject, check_mesh
from drake_vmc.station.scenario import (
    ObjectSpec,
    PrimitiveSpec,
    SupportSpec,
    ValidationConfig,
    ValidationScenario,
    weight_warning,
)
from drake_vmc.station.setup import StationSetup
from drake_vmc.station.station import Station, build_station
from drake_vmc.station.verdict import (
    DIGITS,
    Criterion,
    GraspOutcome,
    Reason,
    TrialSignals,
    approach_displacement,
    judge,
    rise_of,
    slip_history,
    slip_of,
)
from drake_vmc.vmc.plan import GraspPlan
from drake_vmc.vmc.planner import planner_divergence

# The plant state is logged this often (s): the slip is measured on these
# samples.
LOG_PERIOD = 0.05


def _object_body(station: Station):
    return station.plant.GetBodyByName("object")


def _contact_summary(station: Station, plant_context):
    plant = station.plant
    results = plant.get_contact_results_output_port().Eval(plant_context)
    inspector = plant.get_geometry_query_input_port().Eval(plant_context).inspector()
    obj_geoms = set(plant.GetCollisionGeometriesForBody(_object_body(station)))
    counts = {d: 0 for d in DIGITS}
    grip = 0.0
    n_hydro = n_point = 0
    for other, f, hydro in contacts_with(results, obj_geoms):
        if other in station.support_ids:
            continue
        if hydro:
            n_hydro += 1
            grip += f
            d = digit_of(inspector.GetName(other))
            if d is not None:
                counts[d] += 1
        else:
            n_point += 1
    return counts, grip, n_hydro, n_point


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


def object_warnings(scenario: ValidationScenario, mass: float) -> list[str]:
    """What is doubtful about the scenario's object before the trial: a
    mesh that is not closed (``real_objects.check_mesh``), a weight above
    the grip's estimated capacity (``scenario.weight_warning``)."""
    out = check_mesh(scenario.object.mesh) if scenario.object.kind == "mesh" else []
    heavy = weight_warning(mass, scenario.validation)
    return out + ([heavy] if heavy else [])


def _trial_diagram(station: Station, inputs: dict | None):
    """The station with its inputs fed and its recorded outputs logged:
    (root diagram, loggers of plant_state, object_contact, digit_forces and
    hand_net_actuation)."""
    builder = DiagramBuilder()
    sd = builder.AddNamedSystem("station", station.diagram)
    for name, system in (inputs or {}).items():
        src = builder.AddNamedSystem(f"{name}_source", system)
        builder.Connect(src.get_output_port(), sd.GetInputPort(name))
    logs = tuple(
        LogVectorOutput(sd.GetOutputPort(name), builder, LOG_PERIOD)
        for name in (
            "plant_state",
            "object_contact",
            "digit_forces",
            "hand_net_actuation",
        )
    )
    return builder.Build(), logs


def criterion(config: ValidationConfig) -> Criterion:
    """The verdict's thresholds of ``config``."""
    return Criterion(
        lift_height=config.lift_height,
        rise_fraction=config.rise_fraction,
        slip_bound=config.slip_bound,
        push_tolerance=config.push_tolerance,
    )


def run_trial(
    scenario: ValidationScenario | StationSetup,
    *,
    plan: GraspPlan | None = None,
    meshcat: Meshcat | None = None,
    extend=None,
    inputs: dict | None = None,
) -> GraspOutcome:
    """Runs one trial of ``scenario`` and judges it (``verdict.judge``).

    The object settles on its support with the hand at its pre-grasp pose,
    the arm moves the hand to the grasp pose along the approach path (where
    it may touch and push the object), the hand tracks its references over
    the close time, the arm lifts by ``lift_height`` in ``lift_time`` and
    holds for ``hold_time``. An arm that cannot reach the pre-grasp, the path
    or the lift is "unreachable"; physics that fails (or an online planner
    that diverges) is "diverged"; both with the message in ``detail``.
    ``plan`` and ``extend`` are passed to ``station.build_station``;
    ``inputs`` maps the station's input ports (``hand_position_reference``,
    ``arm_desired_state``: a scenario's "input_port" references) to the
    systems that feed them (a ``TrajectorySource``, say). A
    ``setup.StationSetup`` (``resolve_station``'s, changed) is assembled as
    it is.
    """
    given = scenario.scenario if isinstance(scenario, StationSetup) else scenario
    config: ValidationConfig = given.validation
    wall0 = time.perf_counter()
    try:
        station = build_station(scenario, meshcat, plan=plan, extend=extend)
    except UnreachableError as e:
        return _not_run(Reason.UNREACHABLE, str(e), wall0, plan, config)
    warnings = object_warnings(given, station.object_model.mass)
    plan = station.plan
    plant = station.plant
    root, (state_log, contact_log, digit_log, torque_log) = _trial_diagram(
        station, inputs
    )
    simulator = Simulator(root)
    ctx = simulator.get_mutable_context()
    monitor = _monitor(station, root, ctx)
    if monitor is not None:
        simulator.set_monitor(monitor)
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    simulator.Initialize()
    if meshcat is not None:
        meshcat.StartRecording(set_visualizations_while_recording=False)
    try:
        simulator.AdvanceTo(station.phases.end)
    except RuntimeError as e:
        # A NaN pose, a contact solver that gives up or a diverging online
        # planner: the trial has no verdict from physics; record it as
        # failed, with the message.
        t_fail = ctx.get_time()
        return _not_run(
            Reason.DIVERGED,
            f"at t = {t_fail:.3f} s: {e}",
            wall0,
            plan,
            config,
            station=station,
            sim_time=t_fail,
        )
    finally:
        if meshcat is not None:
            meshcat.StopRecording()
            meshcat.PublishRecording()
    contacts = _contact_summary(station, pctx)
    signals, tilt = _signals(station, state_log.FindLog(ctx), contact_log.FindLog(ctx))
    reason = judge(signals, criterion(config))
    counts, grip, n_hydro, n_point = contacts
    torques = _closing_finger_torques(station, torque_log.FindLog(ctx))
    return GraspOutcome(
        success=reason is Reason.HELD,
        reason=reason,
        slip=slip_of(signals),
        tilt_deg=float(tilt[-1]),
        lift=rise_of(signals),
        contacts=counts,
        grip_force=grip,
        hydroelastic_contacts=n_hydro,
        point_contacts=n_point,
        object_mass=station.object_model.mass,
        sim_time=station.phases.end,
        wall_time=time.perf_counter() - wall0,
        plan_wall_time=plan.wall_time if plan is not None else 0.0,
        approach_overlap=station.approach_overlap,
        approach_displacement=approach_displacement(signals),
        approach_clearance=station.approach_clearance,
        max_finger_torque=float(torques.max()) if torques.size else 0.0,
        finger_torque_limit=config.finger_effort,
        times=signals.times,
        lift_history=signals.p_WO[:, 2] - signals.p_WO[0, 2],
        tilt_history=tilt,
        grip_history=signals.hand_force,
        digit_force_history=digit_log.FindLog(ctx).data().T[: len(signals.times)],
        slip_history=slip_history(signals),
        warnings=warnings,
    )


def _not_run(
    reason: Reason,
    detail: str,
    wall0: float,
    plan,
    config: ValidationConfig,
    *,
    station: Station | None = None,
    sim_time: float = 0.0,
) -> GraspOutcome:
    """The outcome of a trial that has no verdict from physics (``station``:
    the one built, if it was)."""
    return GraspOutcome(
        success=False,
        reason=reason,
        slip=float("nan"),
        tilt_deg=0.0,
        lift=0.0,
        contacts={d: 0 for d in DIGITS},
        grip_force=0.0,
        hydroelastic_contacts=0,
        point_contacts=0,
        object_mass=station.object_model.mass if station else 0.0,
        sim_time=sim_time,
        wall_time=time.perf_counter() - wall0,
        plan_wall_time=plan.wall_time if plan is not None else 0.0,
        approach_overlap=station.approach_overlap if station else 0.0,
        approach_clearance=station.approach_clearance if station else float("nan"),
        finger_torque_limit=config.finger_effort,
        detail=detail,
    )


def _closing_finger_torques(station: Station, tau) -> np.ndarray:
    """|torque| of the finger and thumb actuators from the closure on."""
    fingers = _finger_actuators(station)
    closing = tau.sample_times() >= station.phases.close - 1e-9
    return np.abs(tau.data()[np.ix_(fingers, closing)])


def no_trial(reason: Reason, detail: str, config: ValidationConfig) -> GraspOutcome:
    """The outcome of a trial that was not run (``Reason.NO_GRASP``: no
    grasp suits the object), ``detail`` saying why."""
    return _not_run(reason, detail, time.perf_counter(), None, config)


def _finger_actuators(station: Station) -> list[int]:
    """Indices, in the hand's actuation vector, of the finger and thumb
    actuators (not the wrist)."""
    plant = station.plant
    names = [
        plant.get_joint_actuator(a).joint().name()
        for a in plant.GetJointActuatorIndices(station.hand)
    ]
    return [k for k, n in enumerate(names) if not n.startswith("rh_WR")]


def _signals(
    station: Station, state_log, contact_log
) -> tuple[TrialSignals, np.ndarray]:
    """The recorded signals (object in world and relative to the palm, by
    forward kinematics of the logged plant states; the object's contacts)
    and the object's rotation from its start (deg) at the same samples."""
    plant = station.plant
    body, palm = _object_body(station), plant.GetBodyByName("rh_palm")
    fk = plant.CreateDefaultContext()
    times, data = state_log.sample_times(), state_log.data()
    p_WO, p_CO, tilt = [], [], []
    for x in data.T:
        plant.SetPositionsAndVelocities(fk, x)
        X_WC = plant.EvalBodyPoseInWorld(fk, palm)
        X_WO = plant.EvalBodyPoseInWorld(fk, body)
        p_WO.append(X_WO.translation())
        p_CO.append((X_WC.inverse() @ X_WO).translation())
        tilt.append(_tilt_deg(station, X_WO.rotation()))
    contact = contact_log.data()
    n = min(len(times), contact.shape[1])
    signals = TrialSignals(
        times=times[:n],
        p_WO=np.array(p_WO).reshape(-1, 3)[:n],
        p_CO=np.array(p_CO).reshape(-1, 3)[:n],
        hand_force=contact[0, :n],
        support_contact=contact[2, :n] > 0.5,
        t_close=station.phases.close,
        t_lift=station.phases.lift,
    )
    return signals, np.array(tilt[:n])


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
        return ObjectSpec(
            kind="mesh",
            mesh=str(obj.path),
            mass=obj.mass,
            mesh_collision=obj.collision,
            X_PO=X,
        )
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


def primitive_scenario(
    primitive,
    obj: RealObject | None = None,
    *,
    X_PO: RigidTransform | None = None,
    X_WP: RigidTransform | None = None,
    config: ValidationConfig | None = None,
    support: SupportSpec | None = None,
    object_mass: float | None = None,
    grasp_type: str = "",
    params=None,
    hand_reference: str = "plan",
) -> ValidationScenario:
    """The scenario of a grasp planned on ``primitive`` (at X_WP; None: the
    grasp's placement) validated on ``obj`` (None: the primitive) at pose
    error ``X_PO``, on ``support``."""
    return ValidationScenario(
        primitive=PrimitiveSpec.of(primitive),
        grasp_type=grasp_type,
        params=params,
        object=object_spec(obj, X_PO, object_mass),
        primitive_pose=None
        if X_WP is None
        else Transform(as_rigid_transform(X_WP, "X_WP")),
        support=support or SupportSpec(),
        hand_reference=hand_reference,
        validation=config or ValidationConfig(),
    )


def grasp_scenario(
    plan: GraspPlan,
    obj: RealObject | None = None,
    *,
    X_PO: RigidTransform | None = None,
    X_WP: RigidTransform | None = None,
    config: ValidationConfig | None = None,
    support: SupportSpec | None = None,
    object_mass: float | None = None,
    online: bool = False,
    hand_reference: str | None = None,
) -> ValidationScenario:
    """The scenario of ``plan`` validated on the real object ``obj`` (None:
    the plan's primitive) at pose error ``X_PO`` (see ``validate_grasp``)."""
    return primitive_scenario(
        plan.primitive,
        obj,
        X_PO=X_PO,
        X_WP=X_WP,
        config=config,
        support=support,
        object_mass=object_mass,
        grasp_type=plan.grasp_type.value,
        params=plan.params,
        hand_reference=hand_reference or ("online" if online else "plan"),
    )


def validate_grasp(
    plan: GraspPlan,
    obj: RealObject | None = None,
    *,
    X_PO: RigidTransform | None = None,
    X_WP: RigidTransform | None = None,
    config: ValidationConfig | None = None,
    support: SupportSpec | None = None,
    object_mass: float | None = None,
    meshcat: Meshcat | None = None,
    online: bool = False,
    extend=None,
    hand_reference: str | None = None,
) -> GraspOutcome:
    """Validates ``plan`` on the real object ``obj`` (None: the plan's
    primitive) at pose error ``X_PO``: ``run_trial`` of the scenario these
    make (``grasp_scenario``). ``X_WP`` puts the planned primitive in W
    (None: the grasp's placement on its support). ``online=True`` streams
    the references from the planner diagram in real time instead of
    replaying the plan; ``hand_reference`` (``ValidationScenario``'s)
    overrides ``online``."""
    scenario = grasp_scenario(
        plan,
        obj,
        X_PO=X_PO,
        X_WP=X_WP,
        config=config,
        support=support,
        object_mass=object_mass,
        online=online,
        hand_reference=hand_reference,
    )
    return run_trial(scenario, plan=plan, meshcat=meshcat, extend=extend)
