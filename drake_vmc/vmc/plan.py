"""The plan record: what ``plan_grasp`` returns, saved and loaded as .npz."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump_typed
from pydrake.math import RigidTransform
from pydrake.trajectories import PiecewisePolynomial

from drake_vmc.common.checks import load_yaml_config
from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Primitive, as_rigid_transform, make_primitive
from drake_vmc.common.robots import HAND_JOINT_NAMES, coupled_reference
from drake_vmc.common.support_plane import SupportPlane
from drake_vmc.vmc.closure_replay import closure_samples

# Bumped when the file layout changes; load() refuses other versions.
PLAN_FILE_VERSION = 2


def primitive_to_dict(primitive: Primitive) -> dict:
    """kind, sizes and X_WP (4x4 nested lists) of a primitive."""
    d = dict(kind=primitive.kind, X_WP=primitive.X_WP.GetAsMatrix4().tolist())
    if primitive.kind == "box":
        d["size"] = list(primitive.size)
    else:
        d["radius"] = primitive.radius
        if primitive.kind == "cylinder":
            d["length"] = primitive.length
    return d


def primitive_from_dict(d: dict) -> Primitive:
    d = dict(d)
    kind = d.pop("kind")
    if "size" in d:
        d["size"] = tuple(d["size"])
    d["X_WP"] = np.asarray(d["X_WP"], dtype=float)
    return make_primitive(kind, **d)


@dataclasses.dataclass
class GraspPlan:
    """The result of ``plan_grasp``: references for the real hand and diagnostics."""

    grasp_type: GraspType
    primitive: Primitive
    params: GraspParams
    # The hand base in the primitive frame, as planned.
    X_PH: RigidTransform
    joint_names: tuple[str, ...]
    # Joint positions (24, Shadow order) over virtual time, first-order hold.
    q_trajectory: PiecewisePolynomial
    q_final: np.ndarray
    # Terminal positions at the end, in P (n, 3), and the points they attract.
    terminal_positions: np.ndarray
    terminal_points: tuple[str, ...]
    converged: bool
    # "converged", or the cap the settling hit: "iteration_cap" (the
    # energy minimisation) or "time_cap" (the integrated settling).
    end_reason: str
    # Virtual time of the closure phase and of the settling phase (s; 0
    # when the settling is solved as an energy minimum, see
    # ``PlannerConfig.settle_method``).
    closure_duration: float
    settle_duration: float
    wall_time: float
    # Wall time of the closure phase's integration alone (s).
    closure_wall_time: float
    # Per attractor: |z| − z_rest at the end (m); 0 means at its rest depth.
    attractor_depth_error: dict[str, float]
    # Deepest entry of the hand's collision geometry into the primitive (m).
    max_penetration: float
    # Entry depth of each hand collision geometry into the primitive (m).
    penetrations: dict[str, float]
    # Replica's largest excursion beyond a joint limit (rad), >= 0.
    max_limit_violation: float
    # Per digit ("ff", "mf", "rf", "lf", "th"), the closure time (s, from
    # its start) at which its first pad reaches the primitive surface
    # (``digit_arrivals.digit_arrival_times``); digits that never do are
    # left out. None until first asked for (``digit_arrivals.arrivals``):
    # only a replayed plan needs them, and a plan only scored
    # (``objects.choice``) is never replayed.
    digit_arrival_times: dict[str, float] | None
    # Newton steps of the energy minimisation (0 when integrated).
    settle_iterations: int = 0
    # The support plane (in P) the mechanism had, None for the published
    # mechanism (``virtual_plane.VirtualPlane``).
    support_plane: SupportPlane | None = None

    @property
    def squeeze_depth(self) -> float:
        return self.params.squeeze_depth

    @property
    def virtual_duration(self) -> float:
        """Virtual time to convergence, closure plus settling (s)."""
        return self.closure_duration + self.settle_duration

    def trajectory(
        self,
        close_time: float | None = None,
        *,
        start_time: float = 0.0,
        synchronous: bool = True,
        free_wrist: str = "replayed",
    ) -> PiecewisePolynomial:
        """The real hand's references (24, Shadow order, J1/J2 coupled by
        ``robots.coupled_reference``) as a first-order-hold trajectory that a
        ``TrajectorySource`` plays: the preshape held until ``start_time``
        (s), the closure over ``close_time`` (s; default its virtual
        duration) with the digits re-timed to arrive together
        (``closure_replay``; ``synchronous`` False: as recorded; a free
        wrist moved as ``free_wrist`` says, ``closure_replay.
        FREE_WRIST_MODES``), then the settled grasp held."""
        T = self.closure_duration if close_time is None else float(close_time)
        if not (np.isfinite(T) and T > 0):
            raise ValueError(f"close_time must be > 0 s, got {close_time!r}")
        if not (np.isfinite(start_time) and start_time >= 0):
            raise ValueError(f"start_time must be >= 0 s, got {start_time!r}")
        tau, samples = closure_samples(self, synchronous, free_wrist)
        times = start_time + tau * (T / tau[-1])
        if start_time > 0:
            times = np.concatenate([[0.0], times])
            samples = np.column_stack([samples[:, 0], samples])
        coupled = np.column_stack([coupled_reference(q) for q in samples.T])
        return PiecewisePolynomial.FirstOrderHold(times, coupled)

    def q_final_by_name(self) -> dict[str, float]:
        return {
            n: float(q) for n, q in zip(self.joint_names, self.q_final, strict=True)
        }

    def coupled_reference(self, q: np.ndarray | None = None) -> np.ndarray:
        """``robots.coupled_reference`` of ``q`` (default: ``q_final``)."""
        return coupled_reference(self.q_final if q is None else q)

    def to_dict(self) -> dict:
        return dict(
            grasp_type=self.grasp_type.value,
            converged=self.converged,
            end_reason=self.end_reason,
            plan_virtual_s=self.virtual_duration,
            plan_closure_virtual_s=self.closure_duration,
            plan_settle_virtual_s=self.settle_duration,
            plan_settle_iterations=self.settle_iterations,
            plan_wall_s=self.wall_time,
            q_final=self.q_final_by_name(),
            squeeze_depth_m=self.squeeze_depth,
            max_penetration_m=self.max_penetration,
            attractor_depth_error_m=self.attractor_depth_error,
            max_limit_violation_rad=self.max_limit_violation,
            support_plane=None
            if self.support_plane is None
            else self.support_plane.to_dict(),
        )

    def save(self, path: str | Path) -> Path:
        """Writes the whole plan to an .npz file that ``GraspPlan.load`` reads
        back equal (trajectory breakpoints, primitive, parameters, pose and
        diagnostics)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        times = np.array(self.q_trajectory.get_segment_times())
        samples = np.column_stack([self.q_trajectory.value(t) for t in times])
        meta = dict(
            version=PLAN_FILE_VERSION,
            grasp_type=self.grasp_type.value,
            primitive=primitive_to_dict(self.primitive),
            joint_names=list(self.joint_names),
            terminal_points=list(self.terminal_points),
            converged=self.converged,
            end_reason=self.end_reason,
            closure_duration=self.closure_duration,
            settle_duration=self.settle_duration,
            wall_time=self.wall_time,
            closure_wall_time=self.closure_wall_time,
            attractor_depth_error=self.attractor_depth_error,
            max_penetration=self.max_penetration,
            penetrations=self.penetrations,
            max_limit_violation=self.max_limit_violation,
            settle_iterations=self.settle_iterations,
            digit_arrival_times=self.digit_arrival_times,
            support_plane=None
            if self.support_plane is None
            else self.support_plane.to_dict(),
        )
        with path.open("wb") as f:
            np.savez(
                f,
                meta=np.array(json.dumps(meta)),
                params=np.array(yaml_dump_typed(self.params)),
                t=times,
                q=samples.T,
                q_final=self.q_final,
                terminal_positions=self.terminal_positions,
                X_PH=self.X_PH.GetAsMatrix4(),
            )
        return path

    @classmethod
    def load(cls, path: str | Path) -> GraspPlan:
        """Reads a plan written by ``save``; ValueError on a bad file."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"plan file {path} does not exist")
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z["meta"]))
                params_yaml = str(z["params"])
                t, q = z["t"], z["q"]
                q_final = z["q_final"].copy()
                p_T = z["terminal_positions"].copy()
                X_PH = z["X_PH"].copy()
        except (OSError, KeyError, ValueError) as e:
            raise ValueError(f"plan file {path} is not a drake_vmc plan: {e}") from None
        if meta.get("version") != PLAN_FILE_VERSION:
            raise ValueError(
                f"plan file {path} has version {meta.get('version')!r}; this "
                f"drake_vmc reads version {PLAN_FILE_VERSION}"
            )
        if tuple(meta["joint_names"]) != HAND_JOINT_NAMES:
            raise ValueError(f"plan file {path}: joint names differ from Shadow's")
        params = load_yaml_config(GraspParams, data=params_yaml, defaults=GraspParams())
        return cls(
            grasp_type=GraspType.parse(meta["grasp_type"]),
            primitive=primitive_from_dict(meta["primitive"]),
            params=params,
            X_PH=as_rigid_transform(X_PH, "X_PH"),
            joint_names=HAND_JOINT_NAMES,
            q_trajectory=PiecewisePolynomial.FirstOrderHold(t, q.T),
            q_final=q_final,
            terminal_positions=p_T,
            terminal_points=tuple(meta["terminal_points"]),
            converged=bool(meta["converged"]),
            end_reason=meta["end_reason"],
            closure_duration=float(meta["closure_duration"]),
            settle_duration=float(meta["settle_duration"]),
            wall_time=float(meta["wall_time"]),
            closure_wall_time=float(meta["closure_wall_time"]),
            attractor_depth_error=dict(meta["attractor_depth_error"]),
            max_penetration=float(meta["max_penetration"]),
            penetrations=dict(meta["penetrations"]),
            max_limit_violation=float(meta["max_limit_violation"]),
            settle_iterations=int(meta.get("settle_iterations", 0)),
            digit_arrival_times=None
            if meta.get("digit_arrival_times") is None
            else {d: float(t) for d, t in meta["digit_arrival_times"].items()},
            support_plane=SupportPlane.from_dict(meta.get("support_plane")),
        )


def thumb_pad(plan: GraspPlan) -> np.ndarray:
    """The planned position (in P, m) of the thumb's pad: its distal
    terminal."""
    return np.asarray(
        plan.terminal_positions[plan.terminal_points.index("th_distal")], dtype=float
    )
