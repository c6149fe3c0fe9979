"""How the planner's virtual mechanism is integrated and when a plan has
converged (``PlannerConfig``, loadable from YAML)."""

# No `from __future__ import annotations`: PlannerConfig is loaded from YAML
# by yaml_load_typed, which reads its field types.

import dataclasses

from drake_vmc.common.checks import YamlLoadable, check_numeric_fields


@dataclasses.dataclass(kw_only=True)
class PlannerConfig(YamlLoadable):
    """How the virtual mechanism is integrated and when a plan has converged.

    A plan runs in two phases of the same mechanism. The *closure* is
    integrated at ``time_step``: the fingers move, arrive in the order α and
    the Eq. (5) dampers set, and the trajectory is recorded in virtual time.
    It ends once every joint is slower than ``closure_joint_speed``. What
    follows is the *settling*: with Table I's parameters the last
    millimetres of each phalanx creep in over hundreds of virtual seconds, a
    quasi-static motion into the minimum of the mechanism's potential
    energy. By default (``settle_method="energy"``) that minimum is solved
    for directly from the end of the closure (``drake_vmc.vmc.settling``: a
    damped Newton method whose first step is the settling integrator's step
    at ``settle_time_step``); it equals the integrated settling run to a
    tighter bound (tests/test_settling.py). ``settle_method="integrate"``
    integrates the settling with the closure's linearly implicit step at
    ``settle_time_step`` until every joint is slower than
    ``max_joint_speed`` and every terminal slower than
    ``max_terminal_speed``.
    """

    # Closure-phase integration step (s), in (0, 0.05]. 20 ms (a choice):
    # the settled plan agrees with that of 5 ms steps to a few hundredths of
    # a radian (tests/test_planner.py) at a quarter of the cost.
    time_step: float = 0.02
    # How the settling is reached: "energy" (the minimum of the potential
    # energy, solved from the end of the closure: drake_vmc.vmc.settling) or
    # "integrate" (the dynamics continued at settle_time_step; the
    # reference the energy solve is tested against).
    settle_method: str = "energy"
    # Settling-phase integration step (s), in [time_step, 5]; the energy
    # solve's first step is this integrator step, and its stopping rule
    # max_joint_speed / max_terminal_speed times this step.
    settle_time_step: float = 1.0
    # Newton steps of the energy solve at most, > 0.
    max_settle_iterations: int = 200
    # The closure lasts at least this long (s), >= 0 ...
    min_closure_time: float = 1.0
    # ... and at most this long (s), > 0.
    max_closure_time: float = 20.0
    # The closure ends when every joint is slower than this (rad/s), > 0.
    closure_joint_speed: float = 0.05
    # Virtual time cap of the settling phase (s), > 0.
    max_settle_time: float = 5000.0
    # Converged when every joint moves slower than this (rad/s), > 0 ...
    # (bounds 2.5x tighter change no finger's contact depth by more than
    # 0.3 mm on the planning sizes and cost up to 2x the settling time).
    max_joint_speed: float = 5e-4
    # ... and every terminal slides slower than this (m/s), > 0.
    max_terminal_speed: float = 1.25e-5
    # Closure convergence is checked every this much virtual time (s), > 0.
    check_interval: float = 0.05
    # Closure trajectory samples are logged this often (s), > 0.
    log_period: float = 0.02
    # In q_trajectory, the settling phase is compressed into this duration
    # (s), > 0: its path is quasi-static, its virtual duration meaningless to
    # a hand that tracks the references.
    settle_display_time: float = 0.5

    def __post_init__(self):
        check_numeric_fields(
            self, zero_ok=("min_closure_time",), skip=("settle_method",)
        )
        if self.settle_method not in ("energy", "integrate"):
            raise ValueError(
                "PlannerConfig.settle_method must be 'energy' or 'integrate', "
                f"got {self.settle_method!r}"
            )
        if not 0 < self.time_step <= 0.05:
            raise ValueError(
                f"PlannerConfig.time_step must be in (0, 0.05] s, got {self.time_step}"
            )
        if not self.time_step <= self.settle_time_step <= 5.0:
            raise ValueError(
                "PlannerConfig.settle_time_step must be in [time_step, 5] s, "
                f"got {self.settle_time_step}"
            )
