"""The value type the virtual elements send to the virtual hand."""

from __future__ import annotations

import dataclasses

import numpy as np


def row_norms(z: np.ndarray) -> np.ndarray:
    """|z| of each row (np.linalg.norm costs ~3x more on these small arrays)."""
    return np.sqrt(np.einsum("ij,ij->i", z, z))


@dataclasses.dataclass
class GeneralizedForce:
    """A generalized force on the virtual hand with its linearisation.

    ``f`` (nv,) is the force at the current state; ``D`` (nv, nv) is −∂f/∂v and
    ``K`` (nv, nv) approximates −∂f/∂q (geometric terms omitted), both
    symmetric positive semi-definite, for the linearly implicit step of
    HandDynamics.
    """

    f: np.ndarray
    D: np.ndarray
    K: np.ndarray

    @staticmethod
    def Zero(nv: int) -> GeneralizedForce:
        return GeneralizedForce(np.zeros(nv), np.zeros((nv, nv)), np.zeros((nv, nv)))
