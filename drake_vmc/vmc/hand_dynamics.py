"""The virtual replica of the hand, driven by the virtual mechanism (Eq. 1)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import ProximityProperties, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Primitive, primitive_shape
from drake_vmc.common.robots import COUPLED_JOINTS, HAND_JOINT_NAMES, AddShadowHand
from drake_vmc.vmc.forces import GeneralizedForce
from drake_vmc.vmc.hand_points import HandPointKinematics, PointKinematics


def make_virtual_hand_plant(
    primitive: Primitive, X_PH: RigidTransform, scene_graph: SceneGraph | None = None
) -> MultibodyPlant:
    """The independent-J1/J2 hand welded at X_PH, with the primitive's shape
    registered (anchored at P) for visualisation and penetration queries."""
    plant = MultibodyPlant(0.0)
    if scene_graph is not None:
        plant.RegisterAsSourceForSceneGraph(scene_graph)
    AddShadowHand(plant, coupled=False, X_WH=X_PH, hydroelastic=False)
    for i in range(plant.num_actuators()):
        plant.get_mutable_joint_actuator(
            JointActuatorIndex(i)
        ).set_default_rotor_inertia(0.0)
    if scene_graph is not None:
        shape = primitive_shape(primitive)
        plant.RegisterVisualGeometry(
            plant.world_body(),
            RigidTransform(),
            shape,
            "primitive",
            np.array([0.9, 0.5, 0.1, 0.35]),
        )
        plant.RegisterCollisionGeometry(
            plant.world_body(),
            RigidTransform(),
            shape,
            "primitive",
            ProximityProperties(),
        )
    plant.set_gravity_enabled(plant.GetModelInstanceByName("shadow_hand"), False)
    plant.Finalize()
    return plant


def distal_coupling_matrix(params: GraspParams) -> np.ndarray:
    """(24, 24) stiffness K_c (N·m/rad) of the springs that pull each
    finger's J1 to its J2 (``GraspParams.distal_coupling_stiffness``):
    the torque is −K_c q and the energy ½ qᵀ K_c q, zero when J1 = J2
    (the real hand's coupled posture, ``robots.COUPLED_JOINTS``);
    symmetric, positive semi-definite."""
    n = len(HAND_JOINT_NAMES)
    K = np.zeros((n, n))
    k = params.distal_coupling_stiffness
    if k > 0:
        for j1, j2 in COUPLED_JOINTS:
            a, b = HAND_JOINT_NAMES.index(j1), HAND_JOINT_NAMES.index(j2)
            K[a, a] += k
            K[b, b] += k
            K[a, b] -= k
            K[b, a] -= k
    return K


def joint_springs(
    grasp_type: GraspType, params: GraspParams
) -> tuple[np.ndarray, np.ndarray]:
    """Per-joint springs of the grasp (stiffness N·m/rad, rest angle rad).

    Wrist springs to 0 (``wrist_stiffness``; 0 leaves the wrist free); for
    the power sphere, J4 springs that keep the fingers spread: FF, RF and LF
    abduct away from MF by ``spread_angle`` (their J4 < 0 spreads), MF to 0;
    for the lateral pinch, posture springs holding the unused middle, ring
    and little fingers at the preshape (``idle_finger_stiffness``); for the
    tip pinch, the ring and little fingers.
    """
    n = len(HAND_JOINT_NAMES)
    k, q_rest = np.zeros(n), np.zeros(n)
    idx = {name: i for i, name in enumerate(HAND_JOINT_NAMES)}
    idle = {
        GraspType.LATERAL_PINCH: ("MF", "RF", "LF"),
        GraspType.TIP_PINCH: ("RF", "LF"),
    }.get(grasp_type, ())
    if idle:
        for name in HAND_JOINT_NAMES:
            if name[3:5] in idle:
                k[idx[name]] = params.idle_finger_stiffness
                q_rest[idx[name]] = params.preshape.get(name, 0.0)
    for name in ("rh_WRJ2", "rh_WRJ1"):
        k[idx[name]] = params.wrist_stiffness
    if params.spread_stiffness > 0:
        for f, sign in (("FF", -1.0), ("MF", 0.0), ("RF", -1.0), ("LF", -1.0)):
            k[idx[f"rh_{f}J4"]] = params.spread_stiffness
            q_rest[idx[f"rh_{f}J4"]] = sign * params.spread_angle
    return k, q_rest


# A virtual joint faster than this (rad/s) has diverged: the closure moves
# at < 10 rad/s.
MAX_JOINT_SPEED = 1e3


def solve_with_limit_springs(
    A: np.ndarray,
    rhs: np.ndarray,
    q0: np.ndarray,
    scale: float,
    k_lim: float,
    lo: np.ndarray,
    hi: np.ndarray,
    *,
    max_iterations: int = 4,
) -> np.ndarray:
    """y solving A·y = rhs plus the joint-limit dead-zone springs (stiffness
    ``k_lim``) at the joints q = q0 + scale·y ends beyond [lo, hi].

    The springs are piecewise linear: the solve is exact once it is known
    which joints end beyond a limit. That set is predicted (from q0),
    solved for and corrected while it changes (a fixed set lets a long step
    jump across a limit and back, a period-2 cycle). HandDynamics' implicit
    step (y = Δv, scale = h) and the settling's Newton step (y = Δq,
    scale = 1) both use it.
    """
    n = len(q0)
    q_pred = q0
    active = (q0 < lo) | (q0 > hi)
    for _ in range(max_iterations):
        if active.any():
            Aa = A.copy()
            Aa.flat[:: n + 1] += (scale * scale * k_lim) * active
            limit = np.clip(q_pred, lo, hi)
            y = np.linalg.solve(Aa, rhs - (scale * k_lim) * active * (q0 - limit))
        else:
            y = np.linalg.solve(A, rhs)
        q_new = q0 + scale * y
        beyond = (q_new < lo) | (q_new > hi)
        if np.array_equal(active, beyond):
            break
        q_pred, active = q_new, beyond
    return y


class HandDynamics(LeafSystem):
    r"""The virtual hand: a 24-joint Shadow Hand replica, no gravity, no contact.

    .. pydrake_system::

        name: HandDynamics
        input_ports:
        - virtual_object_force
        - virtual_interface_force
        - virtual_support_force
        output_ports:
        - hand_state
        - hand_position_reference
        - point_kinematics

    State x = [q, v] (Shadow joint order) advanced every ``time_step`` by the
    linearly implicit Euler step

        (M + h D + h² K) Δv = h (u − h K v),  v⁺ = v + Δv,  q⁺ = q + h v⁺,

    where ``u = Σ Jᵀ F`` (Eq. 1) sums the ``GeneralizedForce`` inputs (the
    support's, ``virtual_support_force``, only when connected: a
    ``virtual_plane.VirtualPlane``) and
    the replica's own joint elements (ReLU dead-zone springs at the joint
    limits, grasp joint springs, the distal coupling
    ``distal_coupling_matrix``, joint damping), and D, K are their damping
    and stiffness matrices. The dead-zone springs enter K for the joints
    that end the step beyond a limit (an active set iterated to consistency),
    which makes their implicit step exact at any step length. Treating the
    virtual dampers and springs implicitly keeps the step stable on the
    light distal links at tens of ms (by estimate, an explicit step on their
    full Eq. (3) damping would need < 8 ms) without
    changing the equilibrium.

    M(q) and the point Jacobians come from ``plant`` (the independent-J1/J2
    hand welded at X_PH in the primitive frame P, its rotor inertias zeroed:
    the replica carries the link inertias only, as the reference did).
    ``hand_position_reference`` is q clamped to the joint limits.
    ``point_kinematics`` (a ``PointKinematics`` of HAND_POINTS) depends on
    the state only, so the force systems close no algebraic loop.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        grasp_type: GraspType,
        params: GraspParams,
        q0: np.ndarray,
        *,
        time_step: float,
        start_time: float = 0.0,
    ):
        super().__init__()
        self._plant = plant
        self._ctx = plant.CreateDefaultContext()
        self._nq = plant.num_positions()
        assert self._nq == plant.num_velocities() == len(HAND_JOINT_NAMES)
        self._h = time_step
        self._prm = params
        self.grasp_type = grasp_type
        self.q0 = np.array(q0, dtype=float)
        self._kin = HandPointKinematics(plant)
        self.q_lower = plant.GetPositionLowerLimits()
        self.q_upper = plant.GetPositionUpperLimits()
        self._k_joint, self._q_rest = joint_springs(grasp_type, params)
        self._K_c = distal_coupling_matrix(params)
        self._diag_h = time_step * params.joint_damping + time_step**2 * self._k_joint
        n = self._nq
        x0 = np.concatenate([np.asarray(q0, dtype=float), np.zeros(n)])
        self._state = self.DeclareDiscreteState(BasicVector(x0))
        # The first step at start_time: until then the hand holds q0.
        self.DeclarePeriodicDiscreteUpdateEvent(time_step, start_time, self._update)
        zero = AbstractValue.Make(GeneralizedForce.Zero(n))
        self._vo_port = self.DeclareAbstractInputPort("virtual_object_force", zero)
        self._vi_port = self.DeclareAbstractInputPort("virtual_interface_force", zero)
        self._vs_port = self.DeclareAbstractInputPort("virtual_support_force", zero)
        self._state_port = self.DeclareStateOutputPort("hand_state", self._state)
        self._ref_port = self.DeclareVectorOutputPort(
            "hand_position_reference",
            n,
            self._calc_reference,
            prerequisites_of_calc={self.xd_ticket()},
        )
        self._kin_port = self.DeclareAbstractOutputPort(
            "point_kinematics",
            lambda: AbstractValue.Make(PointKinematics.Empty(n)),
            self._calc_kinematics,
            prerequisites_of_calc={self.xd_ticket()},
        )

    def get_virtual_object_force_input_port(self):
        return self._vo_port

    def get_virtual_interface_force_input_port(self):
        return self._vi_port

    def get_virtual_support_force_input_port(self):
        return self._vs_port

    def get_hand_state_output_port(self):
        return self._state_port

    def get_hand_position_reference_output_port(self):
        return self._ref_port

    def get_point_kinematics_output_port(self):
        return self._kin_port

    def plant(self) -> MultibodyPlant:
        return self._plant

    def CalcPointKinematics(
        self, q: np.ndarray, v: np.ndarray | None = None
    ) -> PointKinematics:
        """HAND_POINTS kinematics at (q, v), in the primitive frame P."""
        v = np.zeros(self._nq) if v is None else v
        return self._kin.CalcFromState(np.asarray(q, float), np.asarray(v, float))

    def _set_plant_state(self, x: np.ndarray) -> None:
        self._plant.SetPositionsAndVelocities(self._ctx, x)

    def _update(self, context: Context, state):
        x = context.get_discrete_state(0).get_value()
        n = self._nq
        q, v = x[:n], x[n:]
        fo = self._vo_port.Eval(context)
        fi = self._vi_port.Eval(context)
        self._set_plant_state(x)
        prm, h = self._prm, self._h
        A0 = self._plant.CalcMassMatrix(self._ctx)
        K = fo.K + fi.K
        D = fo.D + fi.D
        f = fo.f + fi.f
        if self._vs_port.HasValue(context):
            fs = self._vs_port.Eval(context)
            K, D, f = K + fs.K, D + fs.D, f + fs.f
        A0 += h * D
        K = K + self._K_c
        A0 += (h * h) * K
        A0.flat[:: len(q) + 1] += self._diag_h
        u = f - self._k_joint * (q - self._q_rest) - prm.joint_damping * v
        u -= self._K_c @ q
        rhs0 = h * (u - h * (K @ v + self._k_joint * v))
        # Joint limits: their dead-zone springs enter the solve for the
        # joints that end the step beyond a limit.
        dv = solve_with_limit_springs(
            A0,
            rhs0,
            q + h * v,
            h,
            prm.joint_limit_stiffness,
            self.q_lower,
            self.q_upper,
        )
        v_new = v + dv
        q_new = q + h * v_new
        state.get_mutable_vector(0).SetFromVector(np.concatenate([q_new, v_new]))

    def DescribeDivergence(self, context: Context) -> str | None:
        """What diverged in this system's state (a non-finite entry or a
        joint faster than ``MAX_JOINT_SPEED``), or None while healthy. The
        planner's Simulator monitor turns it into a failure status."""
        x = context.get_discrete_state(0).get_value()
        # One reduction on the healthy path (NaN fails the comparison);
        # healthy positions stay far below MAX_JOINT_SPEED rad too.
        if np.abs(x).max() <= MAX_JOINT_SPEED:
            return None
        v = x[self._nq :]
        bad = ~np.isfinite(x[: self._nq]) | ~np.isfinite(v)
        bad |= np.abs(np.nan_to_num(x[self._nq :], nan=np.inf)) > MAX_JOINT_SPEED
        bad |= np.abs(x[: self._nq]) > MAX_JOINT_SPEED
        k = int(np.argmax(bad))
        q = x[: self._nq]
        return (
            f"virtual hand diverged at t = {context.get_time():.3f} s: velocity "
            f"of {HAND_JOINT_NAMES[k]} = {v[k]:.3g} rad/s (q = {q[k]:.3g} rad)"
        )

    def _calc_reference(self, context: Context, output):
        q = context.get_discrete_state(0).get_value()[: self._nq]
        output.SetFromVector(np.clip(q, self.q_lower, self.q_upper))

    def _calc_kinematics(self, context: Context, output):
        x = context.get_discrete_state(0).get_value()
        output.set_value(self._kin.CalcFromState(x[: self._nq], x[self._nq :]))

    def CalcKineticEnergy(self, context: Context) -> float:
        x = context.get_discrete_state(0).get_value()
        self._set_plant_state(x)
        v = x[self._nq :]
        return 0.5 * float(v @ self._plant.CalcMassMatrix(self._ctx) @ v)

    def CalcPotentialEnergy(self, context: Context) -> float:
        """Joint-limit dead-zone springs and grasp joint springs (J)."""
        return self.PotentialEnergyAt(
            context.get_discrete_state(0).get_value()[: self._nq]
        )

    def PotentialEnergyAt(self, q: np.ndarray) -> float:
        """``CalcPotentialEnergy`` at joint positions q."""
        over = q - np.clip(q, self.q_lower, self.q_upper)
        return 0.5 * float(
            self._prm.joint_limit_stiffness * over @ over
            + self._k_joint @ (q - self._q_rest) ** 2
            + q @ self._K_c @ q
        )

    def CalcJointSpringForce(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """At rest at q: the torques of the grasp's joint springs (and the
        distal coupling's, ``distal_coupling_matrix``) and their stiffness
        matrix (24 x 24); the limit springs are apart
        (``joint_limit_stiffness``), piecewise linear."""
        f = -self._k_joint * (q - self._q_rest) - self._K_c @ q
        return f, np.diag(self._k_joint) + self._K_c

    @property
    def joint_limit_stiffness(self) -> float:
        return self._prm.joint_limit_stiffness

    def CalcMassMatrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) of the replica."""
        self._set_plant_state(np.concatenate([q, np.zeros(self._nq)]))
        return self._plant.CalcMassMatrix(self._ctx)

    @property
    def joint_damping(self) -> float:
        return self._prm.joint_damping
