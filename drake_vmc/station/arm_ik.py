"""Arm inverse kinematics: UR10e joint positions that put the hand base at a
pose (Drake ``InverseKinematics``).

The IK runs on a kinematic twin of the arm alone (the UR10e, base at its
origin; built once per process), not on the station's plant: its program
has the arm's six joints as its only variables, with the same constraints
and cost. Where the arm stands and carries the hand is read once from a
plant of the robot alone (``station_arm_mount``), so the IK runs before any
station is built.

Frames (the package key): W world, B the arm base, F the flange, H the hand
base.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import SolutionResult, Solve

from drake_vmc.common.robots import (
    UR10E_JOINT_NAMES,
    UR10E_URL,
    AddUr10eWithHand,
    ConfigureParser,
    joint_position_indices,
)

# Largest joint change (rad) between consecutive postures of a Cartesian
# path: its waypoints are centimetres apart, a change this large is a jump
# to another IK branch.
MAX_JOINT_STEP = 0.8


class UnreachableError(ValueError):
    """No arm posture puts the hand at the requested pose."""


def arm_seeds(p_WH: np.ndarray) -> list[np.ndarray]:
    """IK seeds: the nominal posture turned towards the target, elbow up and
    down, wrist either way."""
    pan = float(np.arctan2(p_WH[1], p_WH[0]))
    seeds = []
    for lift, elbow in ((-1.9, 2.0), (-1.2, 1.6), (-2.4, 2.4), (-0.6, -1.6)):
        for w1, w3 in ((-1.7, 0.0), (-1.7, np.pi / 2), (-0.2, -np.pi / 2)):
            seeds.append(np.array([pan, lift, elbow, w1, -1.57, w3]))
    return seeds


_NUDGES = [
    np.array([0.0, 0.0, 0.0, 0.0, 0.1, 0.0]),
    np.array([0.0, 0.0, 0.0, 0.0, -0.1, 0.0]),
    np.array([0.02, -0.03, 0.03, -0.05, 0.05, 0.05]),
]


@dataclasses.dataclass(frozen=True)
class _ArmTwin:
    """The arm alone, for IK: its plant (world = the arm base B; q is the
    six joints in UR10E_JOINT_NAMES order) and its flange."""

    plant: MultibodyPlant
    flange: object


@functools.cache
def _arm_twin() -> _ArmTwin:
    plant = MultibodyPlant(0.0)
    (arm,) = ConfigureParser(Parser(plant)).AddModels(url=UR10E_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", arm))
    plant.Finalize()
    idx = joint_position_indices(plant, arm, UR10E_JOINT_NAMES)
    assert plant.num_positions() == 6 and list(idx) == list(range(6))
    return _ArmTwin(plant, plant.GetFrameByName("flange", arm))


@dataclasses.dataclass(frozen=True)
class ArmMount:
    """Where the station's arm stands and carries the hand: the arm base in
    world X_WB and the hand base on the flange X_FH."""

    X_WB: RigidTransform
    X_FH: RigidTransform


@functools.cache
def station_arm_mount() -> ArmMount:
    """The mount of the UR10e and hand as ``robots.AddUr10eWithHand`` puts
    them in every station (read once per process from a plant of the robot
    alone)."""
    plant = MultibodyPlant(0.001)
    arm, _ = AddUr10eWithHand(plant)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    base = plant.GetFrameByName("base_link", arm)
    flange = plant.GetFrameByName("flange", arm)
    return ArmMount(
        plant.CalcRelativeTransform(ctx, plant.world_frame(), base),
        plant.CalcRelativeTransform(ctx, flange, plant.GetFrameByName("rh_forearm")),
    )


def solve_arm_ik(
    X_WH: RigidTransform,
    q_seed: np.ndarray | None = None,
    *,
    position_tolerance: float = 1e-4,
    angle_tolerance: float = 2e-4,
    mount: ArmMount | None = None,
) -> np.ndarray:
    """UR10e joint positions that put the hand base at X_WH, with the upper
    arm above the base plane and close to the seed (the previous posture
    when given, so that a lift stays on the same branch).

    Tries ``q_seed`` first, then a fixed set of postures turned towards the
    target; raises UnreachableError (with the solver's result) when none
    converges within tolerance. Tolerances 0.1 mm / 2e-4 rad: the solver
    stops on the bounds, and looser ones left the hand up to 1.6 mm off.
    ``mount``: where the arm stands and carries the hand (default: the
    station's, ``station_arm_mount``).
    """
    mount = mount or station_arm_mount()
    X_BH = mount.X_WB.inverse() @ X_WH
    # The seed, then the seed nudged (near the wrist singularity, wrist_2
    # at 0 or π, the solver can stall on the seed itself), then postures
    # turned towards the target.
    near = []
    if q_seed is not None:
        q_seed = np.asarray(q_seed, dtype=float)
        near = [q_seed] + [q_seed + d for d in _NUDGES]
    seeds = near + arm_seeds(X_WH.translation() - mount.X_WB.translation())
    last = None
    for seed in seeds:
        result, q = _solve_ik_once(
            X_BH, mount.X_FH, seed, position_tolerance, angle_tolerance
        )
        if result.is_success():
            return result.GetSolution(q)
        # Near the wrist singularity (wrist_2 at 0 or π, where the wrap's
        # side grasp puts it) the solver can run out of iterations a hair
        # from a solution (0.1 mm, 1e-3 rad off, measured): accept it when
        # the hand is within 2x the position and 10x the angle tolerance
        # (0.1 degrees) and every bound holds.
        if result.get_solution_result() == SolutionResult.kIterationLimit:
            q_arm = result.GetSolution(q)
            lift = q_arm[UR10E_JOINT_NAMES.index("shoulder_lift_joint")]
            if -np.pi <= lift <= 0.0 and _pose_error_ok(
                q_arm, X_BH, mount.X_FH, 2 * position_tolerance, 10 * angle_tolerance
            ):
                return q_arm
        last = result
    p = X_WH.translation()
    raise UnreachableError(
        "the hand pose is unreachable for the UR10e: no IK solution puts "
        f"the hand base at p_WH = {np.round(p, 3).tolist()} with the grasp's "
        f"orientation and the upper arm above the floor ({len(seeds)} seeds; "
        f"{last.get_solver_id().name()}: {last.get_solution_result()})"
    )


def _pose_error_ok(
    q_arm, X_BH, X_FH, position_tolerance: float, angle_tolerance: float
) -> bool:
    twin = _arm_twin()
    plant = twin.plant
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    if np.any(q_arm < lo - 1e-9) or np.any(q_arm > hi + 1e-9):
        return False
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q_arm)
    X = plant.CalcRelativeTransform(ctx, plant.world_frame(), twin.flange) @ X_FH
    dp = np.abs(X.translation() - X_BH.translation()).max()
    dR = X.rotation().inverse().multiply(X_BH.rotation()).ToAngleAxis().angle()
    return dp <= position_tolerance and dR <= angle_tolerance


def _solve_ik_once(X_BH, X_FH, seed, position_tolerance, angle_tolerance):
    twin = _arm_twin()
    plant = twin.plant
    ik = InverseKinematics(plant, with_joint_limits=True)
    p = X_BH.translation()
    tol = np.full(3, position_tolerance)
    ik.AddPositionConstraint(
        twin.flange, X_FH.translation(), plant.world_frame(), p - tol, p + tol
    )
    ik.AddOrientationConstraint(
        twin.flange,
        X_FH.rotation(),
        plant.world_frame(),
        X_BH.rotation(),
        angle_tolerance,
    )
    q = ik.q()
    prog = ik.get_mutable_prog()
    # The arm stands on the floor: its upper arm must stay above the base
    # plane (shoulder lift in [-pi, 0]); otherwise IK may return a posture
    # that passes through the floor.
    k_lift = UR10E_JOINT_NAMES.index("shoulder_lift_joint")
    prog.AddBoundingBoxConstraint(-np.pi, 0.0, q[k_lift])
    prog.AddQuadraticErrorCost(np.eye(6) * 0.1, seed, q)
    prog.SetInitialGuess(q, seed)
    return Solve(prog), q


def _nearest_turn(q_new: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """q_new with each joint shifted by whole turns towards q_ref where the
    limits allow (the UR10e's joints turn ±2π: the same posture, and a
    path through it should not unwind a turn between two waypoints)."""
    plant = _arm_twin().plant
    lo = plant.GetPositionLowerLimits()
    hi = plant.GetPositionUpperLimits()
    turns = np.round((q_ref - q_new) / (2 * np.pi))
    shifted = q_new + 2 * np.pi * turns
    ok = (shifted >= lo) & (shifted <= hi)
    return np.where(ok, shifted, q_new)


def solve_cartesian_path(
    X_WH_start: RigidTransform,
    X_WH_end: RigidTransform,
    fractions: np.ndarray,
    q_seed: np.ndarray | None = None,
    *,
    what: str = "the approach path",
) -> list[np.ndarray]:
    """Arm postures along the straight line from X_WH_start to X_WH_end (same
    orientation) at the given path fractions in [0, 1], each solved from the
    previous one so that the path stays on one IK branch. Raises
    UnreachableError naming ``what`` and the fraction at which no posture
    was found."""
    p0, p1 = X_WH_start.translation(), X_WH_end.translation()
    R = X_WH_end.rotation()
    mount = station_arm_mount()
    qs, q = [], q_seed
    for s in fractions:
        X = RigidTransform(R, (1 - s) * p0 + s * p1)
        try:
            q_next = solve_arm_ik(X, q, mount=mount)
        except UnreachableError as e:
            raise UnreachableError(
                f"{what} is unreachable {100 * s:.0f} % of the way: {e}"
            ) from None
        # Whole turns towards the previous posture; the first posture's
        # joints that IK left within a radian of a ±2π limit (the solver
        # may return pan = 2π − ε for −ε) a turn back from it, so that the
        # path has room to turn on.
        if q is not None:
            q_next = _nearest_turn(q_next, q)
        else:
            near_limit = np.abs(q_next) > 2 * np.pi - 1.0
            q_next = np.where(near_limit, _nearest_turn(q_next, np.zeros(6)), q_next)
        if q is not None and np.abs(q_next - q).max() > MAX_JOINT_STEP:
            # The seed did not converge and a fallback seed found another
            # branch: the joint interpolation between them would swing the
            # arm far off the line.
            raise UnreachableError(
                f"{what} leaves its IK branch {100 * s:.0f} % of the way (a "
                f"joint moves {np.abs(q_next - q).max():.2f} rad between "
                "waypoints)"
            )
        q = q_next
        qs.append(q)
    return qs
