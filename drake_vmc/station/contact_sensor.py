"""A contact sensor on the real object: how hard the hand touches it, with
which digit, and whether it rests on its support, as vector signals to log."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, Context, LeafSystem, ValueProducer

# The hand's digits, in the order of ``digit_forces``.
from drake_vmc.station.verdict import DIGITS


def digit_of(name: str) -> str | None:
    """The digit of a hand geometry or body name (``rh_ffdistal`` -> ff; the
    palm and the little finger's metacarpal -> palm), None for others."""
    for digit in ("ff", "mf", "rf", "lf", "th"):
        if f"rh_{digit}" in name:
            return digit
    if "palm" in name or "lfmetacarpal" in name:
        return "palm"
    return None


def contacts_with(results: ContactResults, ids: set[GeometryId]):
    """(other geometry, force magnitude (N), hydroelastic?) of every contact
    in ``results`` between one of ``ids`` and another geometry."""
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        s = info.contact_surface()
        a, b = s.id_M(), s.id_N()
        if (a in ids) != (b in ids):
            yield (
                (b if a in ids else a),
                math.hypot(*info.F_Ac_W().translational()),
                True,
            )
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        a, b = info.point_pair().id_A, info.point_pair().id_B
        if (a in ids) != (b in ids):
            yield (b if a in ids else a), math.hypot(*info.contact_force()), False


class ObjectContactSensor(LeafSystem):
    """The object's contacts, split into hand and support.

    .. pydrake_system::

        name: ObjectContactSensor
        input_ports:
        - contact_results
        output_ports:
        - object_contact
        - digit_forces

    ``object_contact`` is (hand force, hand contacts, support contact): the
    sum of the force magnitudes (N) of every contact between the object and
    a geometry that is neither the object's nor the support's (the robot),
    their number (hydroelastic surfaces plus point pairs), and 1.0
    when the object touches any support geometry (else 0.0).
    ``digit_forces`` splits the hand force by digit (``DIGITS``: ff, mf, rf,
    lf, th, palm; N), from ``digit_ids`` (geometry -> digit).
    ``contact_results`` is the plant's ``ContactResults`` output.
    """

    def __init__(
        self,
        object_ids: set[GeometryId],
        support_ids: set[GeometryId],
        digit_ids: dict[GeometryId, str] | None = None,
    ):
        super().__init__()
        self._object = set(object_ids)
        self._support = set(support_ids)
        self._digit = {
            g: DIGITS.index(d) for g, d in (digit_ids or {}).items() if d in DIGITS
        }
        self._results = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        # Both outputs read one pass over the contacts (they are logged at
        # the same times).
        self._summary = self.DeclareCacheEntry(
            description="object contact summary",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(np.zeros(3 + len(DIGITS))).Clone,
                calc=self._calc_summary,
            ),
            prerequisites_of_calc={self.input_port_ticket(self._results.get_index())},
        )
        self.DeclareVectorOutputPort(
            "object_contact", 3, self._calc, {self._summary.ticket()}
        )
        self.DeclareVectorOutputPort(
            "digit_forces",
            len(DIGITS),
            self._calc_digits,
            {self._summary.ticket()},
        )

    def get_contact_results_input_port(self):
        return self._results

    def get_object_contact_output_port(self):
        return self.get_output_port(0)

    def get_digit_forces_output_port(self):
        return self.get_output_port(1)

    def _calc_summary(self, context: Context, value: AbstractValue) -> None:
        out = np.zeros(3 + len(DIGITS))
        for other, f, _ in contacts_with(self._results.Eval(context), self._object):
            if other in self._support:
                out[2] = 1.0
            else:
                out[0] += f
                out[1] += 1
                k = self._digit.get(other)
                if k is not None:
                    out[3 + k] += f
        value.set_value(out)

    def _calc(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._summary.Eval(context)[:3])

    def _calc_digits(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._summary.Eval(context)[3:])
