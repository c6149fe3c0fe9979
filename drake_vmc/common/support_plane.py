"""A support plane seen from the primitive: the table an object rests on,
as the virtual mechanism and the plan record know it.

Frames (the package key): W world, P the primitive.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform


@dataclasses.dataclass(frozen=True)
class SupportPlane:
    """The plane ``normal_P · p = offset`` in P (its normal a unit vector
    pointing away from the support, into the free side)."""

    normal_P: tuple[float, float, float]
    offset: float

    def __post_init__(self):
        n = np.asarray(self.normal_P, dtype=float)
        if n.shape != (3,) or not np.isfinite(n).all():
            raise ValueError(
                f"SupportPlane.normal_P must be 3 finite numbers, got {self.normal_P!r}"
            )
        if abs(np.linalg.norm(n) - 1.0) > 1e-6:
            raise ValueError(
                "SupportPlane.normal_P must be a unit vector, got norm "
                f"{np.linalg.norm(n):.6g}"
            )
        if not np.isfinite(self.offset):
            raise ValueError(f"SupportPlane.offset must be finite, got {self.offset!r}")

    @staticmethod
    def under(X_WP: RigidTransform, height: float) -> SupportPlane:
        """The horizontal plane at ``height`` (m, in W: a table's top) seen
        from the primitive at X_WP: its normal W's up in P, its offset the
        height less P's."""
        n_P = X_WP.rotation().inverse().multiply(np.array([0.0, 0.0, 1.0]))
        n_P = n_P / np.linalg.norm(n_P)
        return SupportPlane(
            tuple(float(c) for c in n_P), float(height - X_WP.translation()[2])
        )

    def heights(self, p_PQ: np.ndarray) -> np.ndarray:
        """Signed height of each point (rows of p_PQ) above the plane (m)."""
        return np.atleast_2d(p_PQ) @ np.asarray(self.normal_P) - self.offset

    def to_dict(self) -> dict:
        return dict(normal_P=list(self.normal_P), offset_m=self.offset)

    @staticmethod
    def from_dict(d: dict | None) -> SupportPlane | None:
        """The plane ``to_dict`` wrote (None stays None)."""
        if d is None:
            return None
        return SupportPlane(
            tuple(float(c) for c in d["normal_P"]), float(d["offset_m"])
        )
