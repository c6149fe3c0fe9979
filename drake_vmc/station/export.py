"""A plan a real robot can run: the hand's references and the arm's motion
as trajectories on one clock, and the files a ROS 2 robot's drivers read.

``export_grasp(setup)`` turns a resolved station setup (``setup.
resolve_station``) into an ``ExportedGrasp``: the hand's references (24
joints, Shadow's own names ``rh_FFJ1`` … ``rh_WRJ2``, J1 and J2 of each
coupled finger equal: the real hand's joint-0 controller tracks their sum,
J0 = J1 + J2, as the plan commands it) and the arm's approach, wait, lift
and hold (the UR driver's six joint names), both from t = 0 at the
pre-grasp, and the hand's grasp and pre-grasp poses in the arm's base
frame. ``write_export(grasp, folder)`` writes them as ROS 2 messages in
YAML (what ``ros2 topic pub`` and the message parsers read), as one JSON
file and as a CSV per trajectory.

Limits: every exported position is inside the joint limits, and each
segment of the hand's references is slowed where a joint would exceed its
velocity limit (the validated replay closes in ``close_time``; the real
fingers may not move that fast), the arm waiting for the hand before it
lifts. The limits are the models' (``models/``, generated from the Shadow
E3M5 hand's and the UR10e's published joint ranges and speeds: fingers 2
rad/s, thumb 4 rad/s; UR10e base and shoulder 120 °/s, the others 180 °/s).
The arm's approach is exported unguarded, to the planned grasp pose: run
its last centimetres as a guarded move (the UR's force mode), as the
station's ``GuardedArmTrajectory`` does.

Frames (the package key): B the arm base (``base_link``), H the hand base
(``rh_forearm``), F the flange.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import json
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.trajectories import PiecewisePolynomial

from drake_vmc.common.robots import (
    HAND_JOINT_NAMES,
    UR10E_JOINT_NAMES,
    X_FH,
    AddShadowHand,
    AddUr10eWithHand,
    joint_limits,
)
from drake_vmc.station.arm_ik import station_arm_mount
from drake_vmc.station.arm_motion import TrialPhases
from drake_vmc.station.setup import StationSetup, trial_phases

# The arm's exported samples: this often (s) while it moves.
ARM_SAMPLE_PERIOD = 0.05
# The frame the poses are given in: the UR10e's base link.
BASE_FRAME = "base_link"


@dataclasses.dataclass(frozen=True)
class Limits:
    """Joint position and velocity limits (rad, rad/s), in a joint order."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray


def _limits(plant: MultibodyPlant, model, names) -> Limits:
    lo, hi = joint_limits(plant, model, names)
    v = np.array(
        [plant.GetJointByName(n, model).velocity_upper_limits()[0] for n in names]
    )
    return Limits(lo, hi, v)


@functools.cache
def hand_limits() -> Limits:
    """The hand's joint limits in HAND_JOINT_NAMES order (the model's)."""
    plant = MultibodyPlant(0.0)
    hand = AddShadowHand(plant, coupled=False, hydroelastic=False)
    plant.Finalize()
    return _limits(plant, hand, HAND_JOINT_NAMES)


@functools.cache
def arm_limits() -> Limits:
    """The UR10e's joint limits in UR10E_JOINT_NAMES order (the model's)."""
    plant = MultibodyPlant(0.001)
    arm, _ = AddUr10eWithHand(plant)
    plant.Finalize()
    return _limits(plant, arm, UR10E_JOINT_NAMES)


def within_speed(times: np.ndarray, q: np.ndarray, vmax: np.ndarray) -> np.ndarray:
    """``times`` with each segment of the piecewise-linear path ``q`` ((n, m),
    a column per time) stretched where a joint would move faster than
    ``vmax`` (its own duration kept where none would)."""
    dt = np.diff(times)
    need = np.max(np.abs(np.diff(q, axis=1)) / vmax[:, None], axis=0)
    return np.concatenate([[times[0]], times[0] + np.cumsum(np.maximum(dt, need))])


def on_nanoseconds(times: np.ndarray) -> np.ndarray:
    """``times`` (s) rounded to whole nanoseconds, the resolution of a ROS 2
    ``time_from_start``: the exported points are the trajectory's own."""
    return np.round(np.asarray(times, dtype=float) * 1e9) / 1e9


@dataclasses.dataclass
class ExportedGrasp:
    """A grasp as a robot runs it, every trajectory from t = 0 at the
    pre-grasp (see the module docstring)."""

    # 24 references, HAND_JOINT_NAMES order, first-order hold.
    hand: PiecewisePolynomial
    # The six UR10e joints, UR10E_JOINT_NAMES order, cubic Hermite.
    arm: PiecewisePolynomial
    # The hand base at the grasp and at the pre-grasp, in the arm base B.
    X_BH_grasp: RigidTransform
    X_BH_pregrasp: RigidTransform
    # When each phase starts (s).
    phases: TrialPhases
    # How long the hand's references take to close (s): the validated
    # replay's, lengthened where the fingers' speed limit asks.
    close_time: float


def _hand_trajectory(setup: StationSetup) -> tuple[PiecewisePolynomial, float]:
    plan = setup.grasp.plan
    config = setup.scenario.validation
    start = setup.phases.close
    ref = plan.trajectory(
        setup.close_time,
        start_time=start,
        synchronous=config.synchronous_closure,
        # "latched" exports the replay: the latch is feedback (the wrist's
        # angle at the lift) that the robot's controller applies.
        free_wrist=config.free_wrist,
    )
    times = np.array(ref.get_segment_times())
    q = np.column_stack([ref.value(t).ravel() for t in times])
    lim = hand_limits()
    q = np.clip(q, lim.lower[:, None], lim.upper[:, None])
    times = on_nanoseconds(within_speed(times, q, lim.velocity))
    return PiecewisePolynomial.FirstOrderHold(times, q), float(times[-1] - start)


def _arm_trajectory(setup: StationSetup, phases: TrialPhases) -> PiecewisePolynomial:
    """The unguarded approach, the wait while the hand closes, the lift and
    the hold, sampled every ARM_SAMPLE_PERIOD while the arm moves."""
    nominal = setup.arm.trajectory(
        phases, stop_force=np.inf, period=setup.scenario.validation.time_step
    )

    def span(a, b):
        n = max(2, int(np.ceil((b - a) / ARM_SAMPLE_PERIOD)) + 1)
        return np.linspace(a, b, n)

    times = np.unique(
        np.concatenate(
            [
                [0.0],
                span(phases.approach, phases.close),
                span(phases.lift, phases.hold),
                [phases.end],
            ]
        )
    )
    times = on_nanoseconds(times)
    states = [nominal.desired_state_at(t) for t in times]
    q = np.column_stack([s[0] for s in states])
    v = np.column_stack([s[1] for s in states])
    lim = arm_limits()
    if np.any(q < lim.lower[:, None] - 1e-9) or np.any(q > lim.upper[:, None] + 1e-9):
        raise ValueError("the arm's path leaves the UR10e's joint limits")
    if np.any(np.abs(v) > lim.velocity[:, None]):
        raise ValueError(
            "the arm's path is faster than the UR10e's joint speed limits: "
            "lengthen ValidationConfig.approach_time or lift_time"
        )
    return PiecewisePolynomial.CubicHermite(times, q, v)


def export_grasp(setup: StationSetup) -> ExportedGrasp:
    """The grasp of a resolved ``setup`` (its hand must replay a plan) as
    trajectories a robot runs (see the module docstring)."""
    if setup.grasp.plan is None:
        raise ValueError(
            "export_grasp: the setup streams its references (hand_reference "
            f"{setup.scenario.hand_reference!r}); export a planned grasp"
        )
    hand, close_time = _hand_trajectory(setup)
    phases = trial_phases(setup.scenario.validation, close_time)
    X_WB = station_arm_mount().X_WB
    return ExportedGrasp(
        hand=hand,
        arm=_arm_trajectory(setup, phases),
        X_BH_grasp=X_WB.inverse() @ setup.X_WH,
        X_BH_pregrasp=X_WB.inverse() @ setup.X_WH_pregrasp,
        phases=phases,
        close_time=close_time,
    )


def _duration(t: float) -> dict:
    """A builtin_interfaces Duration (sec, nanosec) of t >= 0 seconds."""
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _header(frame_id: str = "") -> dict:
    return {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id}


def joint_trajectory_msg(names, times, q, v=None) -> dict:
    """A trajectory_msgs/msg/JointTrajectory: its fields and no other.
    ``q`` and ``v`` (velocities, optional: without them a controller
    interpolates positions linearly) have a column per time."""
    points = []
    for k, t in enumerate(times):
        points.append(
            {
                "positions": [float(x) for x in q[:, k]],
                "velocities": [] if v is None else [float(x) for x in v[:, k]],
                "accelerations": [],
                "effort": [],
                "time_from_start": _duration(float(t)),
            }
        )
    return {"header": _header(), "joint_names": list(names), "points": points}


def pose_stamped_msg(X: RigidTransform, frame_id: str = BASE_FRAME) -> dict:
    """A geometry_msgs/msg/PoseStamped of X (quaternion x, y, z, w)."""
    p = X.translation()
    q = X.rotation().ToQuaternion()
    return {
        "header": _header(frame_id),
        "pose": {
            "position": {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])},
            "orientation": {
                "x": float(q.x()),
                "y": float(q.y()),
                "z": float(q.z()),
                "w": float(q.w()),
            },
        },
    }


def _breakpoints(traj: PiecewisePolynomial):
    times = np.array(traj.get_segment_times())
    q = np.column_stack([traj.value(t).ravel() for t in times])
    return times, q


def messages(grasp: ExportedGrasp) -> dict:
    """Every exported message, by file stem."""
    th, qh = _breakpoints(grasp.hand)
    ta, qa = _breakpoints(grasp.arm)
    va = np.column_stack([grasp.arm.EvalDerivative(t, 1).ravel() for t in ta])
    return {
        "hand_trajectory": joint_trajectory_msg(HAND_JOINT_NAMES, th, qh),
        "arm_trajectory": joint_trajectory_msg(UR10E_JOINT_NAMES, ta, qa, va),
        "grasp_pose": pose_stamped_msg(grasp.X_BH_grasp),
        "pregrasp_pose": pose_stamped_msg(grasp.X_BH_pregrasp),
    }


def write_export(grasp: ExportedGrasp, folder: str | Path) -> list[Path]:
    """Writes the grasp into ``folder`` (made if needed): each message as
    ROS 2 YAML (``<stem>.yaml``), all of them as ``grasp.json`` (with the
    phases, the hand's mount on the flange and the limits), and each
    trajectory as CSV (``time_from_start_s`` then a column per joint).
    Returns the files written."""
    import yaml

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    msgs = messages(grasp)
    out = []
    for stem, msg in msgs.items():
        path = folder / f"{stem}.yaml"
        path.write_text(yaml.safe_dump(msg, sort_keys=False, default_flow_style=None))
        out.append(path)
    for stem, names in (
        ("hand_trajectory", HAND_JOINT_NAMES),
        ("arm_trajectory", UR10E_JOINT_NAMES),
    ):
        path = folder / f"{stem}.csv"
        with path.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["time_from_start_s", *names])
            for p in msgs[stem]["points"]:
                d = p["time_from_start"]
                t = d["sec"] + d["nanosec"] * 1e-9
                w.writerow([repr(t), *(repr(x) for x in p["positions"])])
        out.append(path)
    summary = dict(
        msgs,
        phases=dataclasses.asdict(grasp.phases),
        close_time_s=grasp.close_time,
        X_FH=X_FH.GetAsMatrix4().tolist(),
        limits={
            "hand": {
                k: v.tolist() for k, v in dataclasses.asdict(hand_limits()).items()
            },
            "arm": {k: v.tolist() for k, v in dataclasses.asdict(arm_limits()).items()},
        },
    )
    path = folder / "grasp.json"
    path.write_text(json.dumps(summary, indent=1))
    out.append(path)
    return out


def read_joint_trajectory(
    path: str | Path, which: str = ""
) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(joint names, times (n,), positions (joints, n)) of an exported
    trajectory: a ROS 2 YAML JointTrajectory, its CSV, or (``which``:
    "hand_trajectory" or "arm_trajectory") one in ``grasp.json``."""
    path = Path(path)
    if path.suffix == ".csv":
        with path.open(newline="") as f:
            rows = list(csv.reader(f))
        names = rows[0][1:]
        data = np.array([[float(x) for x in r] for r in rows[1:]])
        return names, data[:, 0], data[:, 1:].T
    if path.suffix == ".json":
        msg = json.loads(path.read_text())
        msg = msg[which] if which else msg
    else:
        import yaml

        msg = yaml.safe_load(path.read_text())
    times = np.array(
        [
            p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"]
            for p in msg["points"]
        ]
    )
    q = np.array([p["positions"] for p in msg["points"]]).T
    return list(msg["joint_names"]), times, q
