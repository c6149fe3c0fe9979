"""A grasp that feels: the primitive moved under the virtual hand
(``moving_primitive``) and estimated from the hand's touches (``tactile``),
streamed by the online planner in the station (``online_tactile``)."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import LeafSystem

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere, planning_primitives
from drake_vmc.experiments.specs import perturbation
from drake_vmc.station.scenario import ValidationScenario
from drake_vmc.station.tactile import (
    TactileConfig,
    caught,
    estimate_shift,
    signed_distance,
)
from drake_vmc.station.trial import validate_grasp
from drake_vmc.vmc.hand_points import HAND_POINTS, PointKinematics
from drake_vmc.vmc.moving_primitive import PointKinematicsInPrimitive, kinematics_in
from drake_vmc.vmc.planner import MakeGraspPlanner
from drake_vmc.vmc.planning import plan_grasp
from drake_vmc.vmc.virtual_object import VirtualObject

PRIMITIVES = [
    Sphere(radius=0.03),
    Cylinder(radius=0.025, length=0.12),
    FlatBox(size=(0.025, 0.075, 0.075)),
]


def test_signed_distance_by_hand():
    s = Sphere(radius=0.03)
    np.testing.assert_allclose(
        signed_distance(s, [[0.05, 0, 0], [0, 0.01, 0]]), [0.02, -0.02]
    )
    c = Cylinder(radius=0.02, length=0.1)
    # Beside the side, beyond the cap, beyond the rim (3-4-5), inside.
    got = signed_distance(c, [[0.03, 0, 0], [0, 0, 0.07], [0.05, 0, 0.09], [0, 0, 0]])
    np.testing.assert_allclose(got, [0.01, 0.02, 0.05, -0.02])
    b = FlatBox(size=(0.02, 0.06, 0.08))
    got = signed_distance(b, [[0.03, 0, 0], [0.04, 0.07, 0], [0.005, 0, 0]])
    np.testing.assert_allclose(got, [0.02, np.hypot(0.03, 0.04), -0.005])


def _surface_points(primitive, rng, n=40):
    """Points on the primitive's surface (in P), by projection along ∇φ."""
    p = rng.normal(size=(n, 3)) * primitive.half_extents()
    for _ in range(20):
        d = signed_distance(primitive, p)
        g = np.stack(
            [
                (
                    signed_distance(primitive, p + 1e-6 * e)
                    - signed_distance(primitive, p - 1e-6 * e)
                )
                / 2e-6
                for e in np.eye(3)
            ],
            axis=1,
        )
        p = p - d[:, None] * g
    return p


@pytest.mark.parametrize("prim", PRIMITIVES, ids=["sphere", "cylinder", "box"])
def test_touches_all_round_give_the_shift(prim):
    """Touches on every side of the primitive moved by t: the only shift
    that puts them all on or inside it is t."""
    rng = np.random.default_rng(0)
    t = np.array([0.012, -0.008, 0.006])
    if isinstance(prim, Cylinder):
        t[2] = 0.0  # its side's touches do not see along the axis
        p = _surface_points(prim, rng)
        p = p[np.abs(p[:, 2]) < 0.5 * prim.length - 1e-4]
    else:
        p = _surface_points(prim, rng)
    got = estimate_shift(prim, p + t, np.zeros(3), 0.05, iterations=30)
    np.testing.assert_allclose(got, t, atol=5e-4)


def test_a_touch_moves_the_estimate_along_its_normal_only_when_outside():
    s = Sphere(radius=0.03)
    prior = np.array([0.0, 0.0, 0.0])
    # 5 mm outside, on +x: the surface moves 5 mm towards it.
    got = estimate_shift(s, [[0.035, 0.0, 0.0]], prior, 1e-6, iterations=30)
    np.testing.assert_allclose(got, [0.005, 0.0, 0.0], atol=1e-5)
    # Inside (the squeeze, or a pushed object): nothing moves.
    got = estimate_shift(s, [[0.025, 0.0, 0.0]], prior, 0.05)
    np.testing.assert_array_equal(got, prior)
    # The soft touch: the surface put 15 mm beyond a touch on it.
    got = estimate_shift(
        s, [[0.03, 0.0, 0.0]], prior, 1e-6, iterations=30, offset=0.015
    )
    np.testing.assert_allclose(got, [0.015, 0.0, 0.0], atol=1e-5)
    # No touch: the prior.
    np.testing.assert_array_equal(
        estimate_shift(s, np.zeros((0, 3)), prior, 0.05), prior
    )


def test_opposing_touches_catch_the_object():
    """Touches from opposite sides hold the object between them (the
    estimate then stops); touches from one side, or from two within 120
    deg, do not."""
    s = Sphere(radius=0.03)
    r = 0.03
    assert not caught(s, [[r, 0, 0]])
    assert not caught(s, [[r, 0, 0], [0, r, 0]])  # 90 deg apart
    c, d = np.cos(np.radians(125)), np.sin(np.radians(125))
    assert caught(s, [[r, 0, 0], [r * c, r * d, 0]])
    assert caught(s, [[r, 0, 0], [0, r, 0], [-r, 0, 0]])
    box = FlatBox(size=(0.02, 0.06, 0.06))
    assert caught(box, [[0.01, 0.0, 0.0], [-0.01, 0.01, 0.0]])  # the two faces
    assert not caught(box, [[0.01, 0.0, 0.0], [0.01, 0.02, 0.01]])


def test_kinematics_in_a_moved_primitive_is_consistent():
    """The virtual object's generalized force on the points seen from a
    moved, turned primitive is −∂V/∂q of its energy there (finite
    differences through the same transform), for a linear hand p = A q."""
    rng = np.random.default_rng(2)
    prim = Sphere(radius=0.03)
    dut = VirtualObject(prim, GraspParams.default(GraspType.POWER_SPHERE), nv=4)
    X_PE = RigidTransform(RollPitchYaw(0.3, -0.2, 0.5), [0.004, -0.003, 0.002])
    n = len(HAND_POINTS)
    A = rng.normal(scale=0.01, size=(n, 3, 4))
    b = rng.normal(scale=0.02, size=(n, 3))

    def kin(q):
        p = b + np.einsum("pij,j->pi", A, q)
        return PointKinematics(p, np.zeros((n, 3)), A)

    q = rng.normal(scale=0.5, size=4)
    f = dut.CalcForce(kinematics_in(kin(q), X_PE)).f
    grad = np.zeros(4)
    for k in range(4):
        dq = np.zeros(4)
        dq[k] = 1e-7
        hi = dut.PotentialEnergyAt(kinematics_in(kin(q + dq), X_PE).p)
        lo = dut.PotentialEnergyAt(kinematics_in(kin(q - dq), X_PE).p)
        grad[k] = (hi - lo) / 2e-7
    assert np.abs(f).max() > 1e-4  # some points are pressed
    np.testing.assert_allclose(f, -grad, rtol=1e-5, atol=1e-9)


def test_moving_primitive_ports():
    dut = PointKinematicsInPrimitive()
    assert dut.get_input_port(0).get_name() == "point_kinematics"
    assert dut.get_input_port(1).get_name() == "primitive_pose"
    assert dut.get_output_port(0).get_name() == "point_kinematics_in_primitive"
    planner = MakeGraspPlanner(Sphere(radius=0.03), primitive_pose_input=True)
    assert planner.HasInputPort("primitive_pose")
    assert not MakeGraspPlanner(Sphere(radius=0.03)).HasInputPort("primitive_pose")


def test_tactile_config_and_scenario_reject_bad_input():
    with pytest.raises(ValueError, match="TactileConfig.max_speed"):
        TactileConfig(max_speed=-1.0)
    with pytest.raises(ValueError, match="online_tactile"):
        ValidationScenario(hand_reference="tactile")
    assert ValidationScenario(hand_reference="online_tactile").tactile.period > 0


class _Recorder(LeafSystem):
    """The estimator's primitive pose, sampled every 0.1 s."""

    def __init__(self):
        super().__init__()
        self.log = []
        self.DeclareAbstractInputPort("pose", AbstractValue.Make(RigidTransform()))
        self.DeclarePeriodicPublishEvent(0.1, 0.0, self._publish)

    def _publish(self, context):
        self.log.append(self.get_input_port(0).Eval(context).translation().copy())


@pytest.mark.slow
def test_the_touch_moves_the_primitive_towards_the_object():
    """A ball 2 cm off its planned pose: the fingers that touch it first
    pull the planner's primitive towards where it is, and the hand holds
    it; the estimate ends nearer the ball than the plan was."""
    recorder = _Recorder()

    def extend(builder, plant, scene_graph):
        (est,) = [
            s for s in builder.GetSystems() if s.get_name() == "tactile_estimator"
        ]
        builder.AddSystem(recorder)
        builder.Connect(
            est.get_primitive_pose_output_port(), recorder.get_input_port(0)
        )

    plan = plan_grasp(planning_primitives()["sphere_3.75"], "power_sphere")
    error = np.array([0.02, 0.0, 0.0])
    out = validate_grasp(
        plan,
        X_PO=perturbation("x", float(error[0])),
        hand_reference="online_tactile",
        extend=extend,
    )
    assert out.success, out.reason
    t = recorder.log[-1]
    assert t[0] > 0.005
    assert np.linalg.norm(t - error) < 0.75 * np.linalg.norm(error)
