"""A contact sensor on the real object: how hard the hand touches it and
whether it rests on its support, as a vector signal to log."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, Context, LeafSystem


def contacts_with(results: ContactResults, ids: set[GeometryId]):
    """(other geometry, force magnitude (N), hydroelastic?) of every contact
    in ``results`` between one of ``ids`` and another geometry."""
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        s = info.contact_surface()
        a, b = s.id_M(), s.id_N()
        if (a in ids) != (b in ids):
            f = float(np.linalg.norm(info.F_Ac_W().translational()))
            yield (b if a in ids else a), f, True
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        a, b = info.point_pair().id_A, info.point_pair().id_B
        if (a in ids) != (b in ids):
            yield (
                (b if a in ids else a),
                float(np.linalg.norm(info.contact_force())),
                False,
            )


class ObjectContactSensor(LeafSystem):
    """The object's contacts, split into hand and support.

    .. pydrake_system::

        name: ObjectContactSensor
        input_ports:
        - contact_results
        output_ports:
        - object_contact

    ``object_contact`` is (hand force, hand contacts, support contact): the
    sum of the force magnitudes (N) of every contact between the object and
    a geometry that is neither the object's nor the support's (the robot),
    their number (hydroelastic surfaces plus point pairs), and 1.0
    when the object touches any support geometry (else 0.0).
    ``contact_results`` is the plant's ``ContactResults`` output.
    """

    def __init__(self, object_ids: set[GeometryId], support_ids: set[GeometryId]):
        super().__init__()
        self._object = set(object_ids)
        self._support = set(support_ids)
        self._results = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        self.DeclareVectorOutputPort("object_contact", 3, self._calc)

    def get_contact_results_input_port(self):
        return self._results

    def get_object_contact_output_port(self):
        return self.get_output_port(0)

    def _calc(self, context: Context, output: BasicVector) -> None:
        force = 0.0
        n_hand = 0
        on_support = False
        for other, f, _ in contacts_with(self._results.Eval(context), self._object):
            if other in self._support:
                on_support = True
            else:
                n_hand += 1
                force += f
        output.SetFromVector([force, n_hand, float(on_support)])
