"""Grasp any object given as a mesh: fit its primitive, plan on it,
validate on the mesh.

``grasp_mesh(path)`` samples the mesh's surface, fits a primitive
(``fitting.fit_primitive``), plans the primitive's grasp and validates the
plan on the mesh itself (non-convex, rigid hydroelastic). The object is
presented with its fitted primitive where the planned primitive stands (a
cylinder's axis vertical, a box on its edge, as the grasp places them): the
mesh is placed at X_PO = X_MP⁻¹, M the mesh's frame, so that the plan's
primitive and the fitted one coincide.
"""

from __future__ import annotations

import dataclasses

from pydrake.math import RigidTransform

from drake_vmc.fitting import PrimitiveFit, fit_primitive, sample_surface
from drake_vmc.objects import MeshObject, ObjectError
from drake_vmc.plan import GraspPlan
from drake_vmc.planner import plan_grasp
from drake_vmc.scenario import ValidationConfig
from drake_vmc.trial import validate_grasp
from drake_vmc.verdict import GraspOutcome

# Surface samples for the fit (uniform by area, seeded).
FIT_SAMPLES = 3000


def fit_mesh(path: str, *, kind: str | None = None, seed: int = 0) -> PrimitiveFit:
    """``fit_primitive`` of FIT_SAMPLES points sampled on the mesh at ``path``
    (in its own frame M)."""
    import trimesh

    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as e:  # noqa: BLE001 - trimesh raises many types
        raise ObjectError(f"object mesh {path!r} could not be read: {e}") from None
    if mesh.is_empty or len(mesh.faces) == 0:
        raise ObjectError(f"object mesh {path!r} has no faces")
    points, normals = sample_surface(mesh, FIT_SAMPLES, seed=seed)
    return fit_primitive(points, normals=normals, kind=kind, seed=seed)


@dataclasses.dataclass
class MeshGrasp:
    fit: PrimitiveFit
    plan: GraspPlan
    outcome: GraspOutcome


def grasp_mesh(
    path: str,
    *,
    mass: float | None = None,
    kind: str | None = None,
    config: ValidationConfig | None = None,
    meshcat=None,
    seed: int = 0,
) -> MeshGrasp:
    """Fits, plans and validates a grasp of the mesh at ``path`` (``mass``
    None: the validation's density x its volume; ``kind`` forces the
    primitive). Raises FitError when no graspable primitive fits it."""
    fit = fit_mesh(path, kind=kind, seed=seed)
    # The primitive's sizes in its own frame: the plan's primitive frame.
    primitive = dataclasses.replace(fit.primitive, X_WP=RigidTransform())
    plan = plan_grasp(primitive)
    outcome = validate_grasp(
        plan,
        MeshObject(path=str(path), mass=mass),
        X_PO=fit.primitive.X_WP.inverse(),
        config=config,
        meshcat=meshcat,
    )
    return MeshGrasp(fit=fit, plan=plan, outcome=outcome)
