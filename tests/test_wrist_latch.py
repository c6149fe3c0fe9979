"""The free wrist's latch (``station.wrist_latch.WristLatch``): from the
lift on, the wrist's references are the angles it had when the lift
began; the references pass through before, and every other joint's
always."""

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_vmc.common.primitives import Sphere
from drake_vmc.common.robots import HAND_JOINT_NAMES
from drake_vmc.station.scenario import (
    PrimitiveSpec,
    ValidationConfig,
    ValidationScenario,
)
from drake_vmc.station.station import build_station
from drake_vmc.station.wrist_latch import WristLatch

N = len(HAND_JOINT_NAMES)
WRIST = [i for i, n in enumerate(HAND_JOINT_NAMES) if n.startswith("rh_WR")]


def test_the_wrist_is_held_where_it_was_when_the_lift_began():
    dut = WristLatch(0.01, lift_time=0.5)
    assert [dut.get_input_port(i).get_name() for i in range(2)] == [
        "hand_position_reference",
        "hand_state",
    ]
    sim = Simulator(dut)
    ctx = sim.get_mutable_context()
    r = np.linspace(0.1, 0.9, N)
    q = np.zeros(2 * N)
    q[WRIST] = [0.02, -0.01]
    dut.get_input_port(0).FixValue(ctx, r)
    dut.get_input_port(1).FixValue(ctx, q)
    sim.AdvanceTo(0.45)
    np.testing.assert_array_equal(dut.get_output_port().Eval(ctx), r)
    sim.AdvanceTo(0.6)
    # The wrist moves on afterwards (the lift frees it): the latch keeps
    # what it sampled.
    q2 = q.copy()
    q2[WRIST] = [0.3, 0.2]
    dut.get_input_port(1).FixValue(ctx, q2)
    r2 = r + 0.05
    dut.get_input_port(0).FixValue(ctx, r2)
    sim.AdvanceTo(0.8)
    out = dut.get_output_port().Eval(ctx)
    np.testing.assert_array_equal(out[WRIST], [0.02, -0.01])
    others = [i for i in range(N) if i not in WRIST]
    np.testing.assert_array_equal(out[others], r2[others])


def test_the_station_latches_only_a_free_wrist():
    """With ``free_wrist`` "latched" the power sphere's station (a free
    wrist) has the latch in front of the hand's references; the wrap's (a
    sprung wrist) and the default's have none."""

    def names(mode, **kw):
        s = ValidationScenario(validation=ValidationConfig(free_wrist=mode), **kw)
        return {system.get_name() for system in build_station(s).diagram.GetSystems()}

    ball = dict(primitive=PrimitiveSpec.of(Sphere(radius=0.0375)))
    assert "wrist_latch" in names("latched", **ball)
    assert "wrist_latch" not in names("replayed", **ball)
    assert ValidationScenario().make_grasp_type().value == "medium_wrap"
    assert "wrist_latch" not in names("latched")
