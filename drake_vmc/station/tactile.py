"""A grasp that feels: the primitive's pose estimated from the hand's touch.

The published planner closes the virtual hand on the primitive where vision
put it, and names following the touch as future work. Here the touch moves
the primitive: ``TactilePrimitiveEstimator`` reads where the hand touches
the object (the contact points and forces that a tactile hand senses, from
the station plant's contact results) and the hand base's pose (the arm's
and wrist's own kinematics), and moves the planner's primitive (its
``primitive_pose`` input, ``moving_primitive``) so that its surface passes
through the touches. Fingers that touch early, on an object nearer than
planned, pull the primitive towards themselves and the other fingers'
terminals with it; the grasp closes round where the object is.

The estimate is the translation t of the primitive (in its planned frame P)
that puts the touches on its surface, a Gauss-Newton least-squares fit of
its signed distance, ``min Σ φ(p_i − t)² + λ|t − t_prev|²``: a few touches
fix the translation along their normals (a side's touch says nothing of
the axis along it; λ keeps what is not observed where it was). Rotation is
not estimated: two or three patches on a cylinder or a sphere do not
observe it, and the hand's compliance absorbs a small turn.

Passivity. The estimate enters the virtual mechanism as an input (the
primitive's pose), so the mechanism stays passive while it is still: with
no new touch it does not move, and the energy of the virtual hand can only
fall (tested). A move does bounded work on the mechanism: the estimate moves
at most ``max_speed`` and stays within ``max_shift`` of the plan, so the
power it can put in is bounded by the springs' force times ``max_speed``,
and it stops when the touches lie on the surface (the loop's fixed point).

Frames (the package key): W world, H the hand base (``rh_forearm``), P the
planner's primitive (where the plan put it, fixed to the hand base at
X_HP), E the primitive where the touch puts it.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field
# types of TactileConfig.
import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_vmc.common.checks import YamlLoadable, check_numeric_fields
from drake_vmc.common.primitives import Primitive, primitive_shape, shape_sdf


@dataclasses.dataclass(kw_only=True)
class TactileConfig(YamlLoadable):
    """The tactile estimator (``hand_reference`` "online_tactile")."""

    # s, > 0: the estimate's update period (a tactile array's 50 Hz frames).
    period: float = 0.02
    # N, > 0: a contact that presses with less is not a touch (a tactile
    # pad's threshold; below it a contact patch is a grazing one).
    min_force: float = 0.1
    # m/s, > 0: the estimate moves at most this fast, slower than the
    # virtual fingertips close, so that they follow it (and the work it
    # does on the mechanism stays bounded).
    max_speed: float = 0.05
    # m, > 0: the estimate stays within this of the planned pose (the pose
    # errors a primitive fitted by vision makes are a few centimetres).
    max_shift: float = 0.06
    # > 0: the prior's weight, in touches: the estimate holds where it was
    # along what the touches do not observe, and moves freely along what
    # they do.
    prior_weight: float = 0.05
    # >= 0: until the object is caught (``caught``), the planner's
    # primitive is put this fraction of the grasp's squeeze depth beyond
    # each touch, so that a pad that touches first rests on the object
    # instead of pressing it in by the squeeze (and pushing a light object
    # off its stand before the others come); caught, the offset is let go
    # and the grip squeezes all round. 0 (the default): the touches lie on
    # the surface; 1 dropped balls that 0 holds (the far digits, closing
    # a squeeze deeper, pushed them out of the near ones).
    soft_touch: float = 0.0

    def __post_init__(self):
        check_numeric_fields(self, zero_ok=("soft_touch",))


def signed_distance(primitive: Primitive, p: np.ndarray) -> np.ndarray:
    """The primitive's signed distance (m; < 0 inside) at the rows of ``p``
    (n, 3, in P): its shape's (``primitives.shape_sdf``)."""
    return shape_sdf(primitive_shape(primitive), p)


def _normals(shape, p: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """∇φ of the Drake ``shape`` at the rows of ``p`` (central differences;
    φ is piecewise smooth)."""
    g = np.empty_like(p)
    for k in range(3):
        d = np.zeros(3)
        d[k] = h
        g[:, k] = (shape_sdf(shape, p + d) - shape_sdf(shape, p - d)) / (2 * h)
    return g


def estimate_shift(
    primitive: Primitive,
    p_P: np.ndarray,
    t_prior: np.ndarray,
    prior_weight: float,
    iterations: int = 8,
    offset: float = 0.0,
) -> np.ndarray:
    """The translation t (3, in P) that puts the touches ``p_P`` (n, 3, in
    P) on or inside the primitive's surface moved by t, at least
    ``offset`` (m) inside: Gauss-Newton on ``Σ max(φ(p_i − t) + offset,
    0)² + prior_weight·|t − t_prior|²``; ``t_prior`` where no touch is
    outside that."""
    t = np.array(t_prior, dtype=float)
    p_P = np.atleast_2d(np.asarray(p_P, dtype=float))
    if len(p_P) == 0:
        return t
    shape = primitive_shape(primitive)
    for _ in range(iterations):
        q = p_P - t
        r = shape_sdf(shape, q) + offset
        # One-sided: a touch outside the surface is an error of the
        # estimate (the object is where the estimate has empty space); one
        # inside is the grasp's squeeze, or an object the finger pushes,
        # which an estimate that followed it would pursue.
        out = r > 0
        if not out.any():
            break
        q, r = q[out], r[out]
        n = _normals(shape, q)
        # d r / d t = −n: the normal equations of the linearised problem.
        A = n.T @ n + prior_weight * np.eye(3)
        b = n.T @ r - prior_weight * (t - t_prior)
        dt = np.linalg.solve(A, b)
        t += dt
        if np.linalg.norm(dt) < 1e-7:
            break
    return t


# The touches catch the object when two of them press from directions this
# far apart or more (their surface normals' cosine at most -0.5, 120 deg).
CATCH_COSINE = -0.5


def caught(primitive: Primitive, q: np.ndarray) -> bool:
    """Whether touches at ``q`` (n, 3, in the estimated primitive's frame E)
    hold the object between them: two whose surface normals oppose
    (``CATCH_COSINE``). From then on what moves the object is the grip
    itself, which an estimate must not chase: the digits on one side push
    it into the other's, and a primitive that followed would keep the
    squeeze on the pushing side and pursue it."""
    if len(q) < 2:
        return False
    n = _normals(primitive_shape(primitive), np.atleast_2d(np.asarray(q, float)))
    n /= np.maximum(np.linalg.norm(n, axis=1), 1e-12)[:, None]
    return bool((n @ n.T).min() <= CATCH_COSINE)


def touch_points(
    results: ContactResults,
    hand_ids: set[GeometryId],
    known_ids: set[GeometryId],
    min_force: float,
) -> np.ndarray:
    """(n, 3) the points (in W) where a hand geometry (``hand_ids``)
    touches something that is neither the hand nor known (``known_ids``:
    the robot and the scene, whose contacts the robot explains from its own
    model) with at least ``min_force``: the hydroelastic patches' centroids
    and the point pairs' points."""
    out = []
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        s = info.contact_surface()
        a, b = s.id_M(), s.id_N()
        other = b if a in hand_ids else a if b in hand_ids else None
        if other is None or other in hand_ids or other in known_ids:
            continue
        if np.linalg.norm(info.F_Ac_W().translational()) >= min_force:
            out.append(s.centroid())
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        a, b = info.point_pair().id_A, info.point_pair().id_B
        other = b if a in hand_ids else a if b in hand_ids else None
        if other is None or other in hand_ids or other in known_ids:
            continue
        if np.linalg.norm(info.contact_force()) >= min_force:
            out.append(info.contact_point())
    return np.array(out, dtype=float).reshape(-1, 3)


class TactilePrimitiveEstimator(LeafSystem):
    """The planner's primitive moved to where the hand touches the object.

    .. pydrake_system::

        name: TactilePrimitiveEstimator
        input_ports:
        - contact_results
        - body_poses
        output_ports:
        - primitive_pose
        - touches

    Every ``config.period`` it takes the touches (``touch_points``) into P
    through the hand base's pose (``body_poses[hand_base]`` · ``X_HP``) and
    fits the shift that puts them on the primitive (``estimate_shift``,
    from the last fit), and the shift that puts them ``touch_offset`` inside
    it (the soft touch, ``TactileConfig.soft_touch``); the planner is given
    the second until the touches catch the object (``caught``), then the
    first, each approached at most ``max_speed`` and within ``max_shift``
    of the plan. Caught, the fit holds. ``primitive_pose`` is X_PE = (I, t)
    for the planner's ``primitive_pose`` input; ``touches`` (1) the number
    of touches at the last update. With no touch the estimate holds, and
    from ``end_time`` on (the station's lift: the touch
    guides the closure; once the hand holds the object the object moves
    with it, and an estimate that followed it as it settles in the grip
    would open the grip after it).
    """

    def __init__(
        self,
        primitive: Primitive,
        X_HP: RigidTransform,
        hand_base: BodyIndex,
        hand_ids: set[GeometryId],
        known_ids: set[GeometryId],
        config: TactileConfig | None = None,
        end_time: float = np.inf,
        touch_offset: float = 0.0,
    ):
        super().__init__()
        self._end_time = float(end_time)
        self._touch_offset = float(touch_offset)
        self._primitive = primitive
        self._X_HP = X_HP
        self._hand_base = int(hand_base)
        self._hand_ids = set(hand_ids)
        self._known_ids = set(known_ids)
        self._config = config or TactileConfig()
        self._results = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        # State: the shift given to the planner (3), the touches at the
        # last update (1), whether the object is caught (1: 1.0 once it
        # is), and the shift fitted to the touches (3).
        self._state = self.DeclareDiscreteState(8)
        self.DeclarePeriodicDiscreteUpdateEvent(self._config.period, 0.0, self._update)
        self._pose_port = self.DeclareAbstractOutputPort(
            "primitive_pose",
            lambda: AbstractValue.Make(RigidTransform()),
            self._calc_pose,
            prerequisites_of_calc={self.xd_ticket()},
        )
        self._touch_port = self.DeclareVectorOutputPort(
            "touches", 1, self._calc_touches, prerequisites_of_calc={self.xd_ticket()}
        )

    def get_contact_results_input_port(self):
        return self._results

    def get_body_poses_input_port(self):
        return self._poses

    def get_primitive_pose_output_port(self):
        return self._pose_port

    def get_touches_output_port(self):
        return self._touch_port

    def _toward(self, t: np.ndarray, target: np.ndarray) -> np.ndarray:
        """``t`` moved towards ``target`` at most max_speed, within
        max_shift of the plan."""
        c = self._config
        step = target - t
        limit = c.max_speed * c.period
        norm = float(np.linalg.norm(step))
        if norm > limit:
            step = step * (limit / norm)
        t_new = t + step
        norm = float(np.linalg.norm(t_new))
        if norm > c.max_shift:
            t_new *= c.max_shift / norm
        return t_new

    def Estimate(
        self, results: ContactResults, X_WH: RigidTransform, x: np.ndarray
    ) -> np.ndarray:
        """The next state from ``x`` (the shift the planner is given, the
        touches, caught, the shift fitted to the touches) for the contact
        ``results`` with the hand base at ``X_WH``."""
        c = self._config
        t, fit = x[:3], x[5:8]
        if x[4] != 0.0:
            # Caught: the touch offset is let go, the grip squeezes all round.
            return np.concatenate([self._toward(t, fit), x[3:]])
        p_W = touch_points(results, self._hand_ids, self._known_ids, c.min_force)
        if len(p_W) == 0:
            return np.concatenate([t, [0.0, 0.0], fit])
        X_PW = (X_WH @ self._X_HP).inverse()
        p_P = (X_PW.rotation().matrix() @ p_W.T).T + X_PW.translation()
        n = float(len(p_W))
        if caught(self._primitive, p_P - fit):
            return np.concatenate([self._toward(t, fit), [n, 1.0], fit])
        fit = self._toward(
            fit, estimate_shift(self._primitive, p_P, fit, c.prior_weight)
        )
        if self._touch_offset == 0.0:
            # Without the soft touch the planner is given the fit itself.
            return np.concatenate([fit, [n, 0.0], fit])
        soft = estimate_shift(
            self._primitive, p_P, t, c.prior_weight, offset=self._touch_offset
        )
        return np.concatenate([self._toward(t, soft), [n, 0.0], fit])

    def _update(self, context: Context, state) -> None:
        x = context.get_discrete_state(0).get_value().copy()
        if context.get_time() < self._end_time:
            X_WH = self._poses.Eval(context)[self._hand_base]
            x = self.Estimate(self._results.Eval(context), X_WH, x)
        state.get_mutable_vector(0).SetFromVector(x)

    def _calc_pose(self, context: Context, output) -> None:
        t = context.get_discrete_state(0).get_value()[:3]
        output.set_value(RigidTransform(np.array(t)))

    def _calc_touches(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(0).get_value()[3:4])

    def caught(self, context: Context) -> bool:
        """Whether the touches have caught the object (the estimate holds)."""
        return bool(context.get_discrete_state(0).get_value()[4])
