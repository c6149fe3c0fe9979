"""A primitive that moves under the virtual hand: its elements in its own frame.

The published planner fixes the primitive where vision put it; a grasp
that feels (its stated future work) moves it to where the hand's touch
finds the object. Rather than give every element a pose input, the hand
points' kinematics are re-expressed in the moved primitive's frame E
before they reach the virtual object and the virtual interface: those
elements then act on the primitive at X_PE unchanged (their terminals slide
on it and move with it), and the generalized forces they return are the
same in any frame (``u = J_Eᵀ F_E = J_Pᵀ R_PE F_E``). The support plane
stays in P: the table does not move with the estimate.

Frames (the package key): P the planner's primitive frame (the virtual
hand's world, the hand base welded at ``X_PH``), E the primitive where it
is estimated to be.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context, LeafSystem

from drake_vmc.vmc.hand_points import PointKinematics


def kinematics_in(kin: PointKinematics, X_PE: RigidTransform) -> PointKinematics:
    """``kin`` (in P) expressed in E: ``p_E = R_EP (p_P − p_PE)``, ``v_E =
    R_EP v_P``, ``J_E = R_EP J_P``. E's own motion is not in ``v_E``: the
    estimate moves slowly next to the fingers (its estimator bounds its
    speed), and the dampers then act on the hand's velocity alone."""
    R_EP = X_PE.rotation().inverse().matrix()
    p = (kin.p - X_PE.translation()) @ R_EP.T
    v = kin.v @ R_EP.T
    J = np.einsum("ij,pjk->pik", R_EP, kin.J)
    return PointKinematics(p, v, J)


class PointKinematicsInPrimitive(LeafSystem):
    """The hand points' kinematics in the moved primitive's frame E.

    .. pydrake_system::

        name: PointKinematicsInPrimitive
        input_ports:
        - point_kinematics
        - primitive_pose
        output_ports:
        - point_kinematics_in_primitive

    ``point_kinematics``: a ``PointKinematics`` in P; ``primitive_pose``: the
    primitive's pose X_PE (a RigidTransform; identity is the published,
    fixed primitive); the output is ``kinematics_in(kin, X_PE)``.
    """

    def __init__(self, nv: int = 24):
        super().__init__()
        self._kin_port = self.DeclareAbstractInputPort(
            "point_kinematics", AbstractValue.Make(PointKinematics.Empty(nv))
        )
        self._pose_port = self.DeclareAbstractInputPort(
            "primitive_pose", AbstractValue.Make(RigidTransform())
        )
        self._out_port = self.DeclareAbstractOutputPort(
            "point_kinematics_in_primitive",
            lambda: AbstractValue.Make(PointKinematics.Empty(nv)),
            self._calc,
            prerequisites_of_calc={
                self.input_port_ticket(self._kin_port.get_index()),
                self.input_port_ticket(self._pose_port.get_index()),
            },
        )

    def get_point_kinematics_input_port(self):
        return self._kin_port

    def get_primitive_pose_input_port(self):
        return self._pose_port

    def get_point_kinematics_output_port(self):
        return self._out_port

    def _calc(self, context: Context, output) -> None:
        output.set_value(
            kinematics_in(self._kin_port.Eval(context), self._pose_port.Eval(context))
        )
