"""The types of the candidate pipeline: a ``Candidate`` (one way to grasp
the object), the ``MeshFits`` it is made from and ``Presentation``, the
registry entry that makes candidates (``candidates`` holds the built-in
entries and the registry).

Frames (the package key): M the mesh's frame, P the primitive.
"""

from __future__ import annotations

import abc
import dataclasses

import numpy as np
from pydrake.math import RigidTransform

from drake_vmc.common.grasps import GraspType
from drake_vmc.objects.fitting import FitError, PrimitiveFit, planning_primitive
from drake_vmc.objects.meshes import fit_mesh
from drake_vmc.objects.presentation import TOPPLE_CHECK_TIME, MeshPresentation
from drake_vmc.station.scenario import ValidationConfig


@dataclasses.dataclass
class Candidate:
    """One way to grasp the object: the presentation, its grasp, which
    registry entry made it and in which resting pose (its index in
    ``resting_ups``; -1: not from a resting pose)."""

    presentation: MeshPresentation
    grasp_type: GraspType
    source: str
    rest: int = -1
    # Which of the primitive's symmetric frames ("" the first): a turn
    # about a standing cylinder's axis, say.
    variant: str = ""

    @property
    def label(self) -> str:
        rest = f" rest {self.rest}" if self.rest >= 0 else ""
        variant = f" {self.variant}" if self.variant else ""
        return f"{self.source}{rest}{variant}"


@dataclasses.dataclass
class MeshFits:
    """The shapes fitted to a mesh: the fit of each shape (``fits``), the
    chosen one when a graspable shape fits the whole object (else None and
    ``error`` says why none does)."""

    fits: dict
    whole: PrimitiveFit | None
    error: FitError | None

    def as_kind(self, kind: str) -> PrimitiveFit | None:
        """The fit presented as its ``kind`` shape, None when that shape is
        not graspable."""
        f = self.fits.get(kind)
        if f is None or not f.graspable:
            return None
        if self.whole is not None and self.whole.kind == kind:
            return self.whole
        base = self.whole.reason if self.whole is not None else str(self.error)
        return PrimitiveFit(
            kind,
            f.primitive,
            self.fits,
            self.whole.kind if self.whole is not None else "",
            f"{base}; presented as its {kind} fit",
        )


def fit_all(path: str, seed: int = 0) -> MeshFits:
    """Every shape's fit to the mesh at ``path`` (``meshes.fit_mesh``)."""
    try:
        whole = fit_mesh(path, seed=seed)
    except FitError as e:
        return MeshFits(e.fits, None, e)
    return MeshFits(whole.fits, whole, None)


class Presentation(abc.ABC):
    """An entry of the presentation registry: ``candidates`` gives the ways
    this presentation puts the mesh at ``path`` before the hand, from its
    fits and its resting ups (the world's up in M, most probable first),
    an empty list where it does not apply."""

    name: str = ""
    grasp_type: GraspType = GraspType.MEDIUM_WRAP
    # The dispositions (DISPOSITIONS) whose objects it presents.
    dispositions: tuple[str, ...] = ("stand",)

    @abc.abstractmethod
    def candidates(
        self, path: str, fits: MeshFits, ups: tuple[np.ndarray, ...]
    ) -> list[Candidate]: ...

    def stand_time(self, config: ValidationConfig) -> float:
        """How long (s) one of its objects must stay put on its fixture, no
        robot near, for its candidate to be tried
        (``presentation.why_unstable``): the fixture test's moment, longer
        for an entry whose poses are not the mesh's rests."""
        return TOPPLE_CHECK_TIME

    def _made(
        self, shown: MeshPresentation, rest: int = -1, variant: str = ""
    ) -> Candidate:
        return Candidate(shown, self.grasp_type, self.name, rest, variant)


def planned_shape(fits: MeshFits, kind: str):
    """(the fit presented as its ``kind`` shape, the primitive to plan on at
    P's origin, X_MP), None when that shape is not graspable."""
    fit = fits.as_kind(kind)
    if fit is None:
        return None
    X_MP = fit.primitive.X_WP
    primitive = planning_primitive(
        dataclasses.replace(fit.primitive, X_WP=RigidTransform())
    )
    return fit, primitive, X_MP
