"""The ``drake-vmc`` command line.

Every subcommand exits 0 on success, 2 on bad input (with a one-line message
naming the argument) and 1 on an internal failure.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np


def _cmd_models(args: argparse.Namespace) -> int:
    from pydrake.multibody.plant import MultibodyPlant

    from drake_vmc.common.robots import (
        HAND_JOINT_NAMES,
        UR10E_JOINT_NAMES,
        AddUr10eWithHand,
    )

    plant = MultibodyPlant(time_step=0.001)
    arm, hand = AddUr10eWithHand(plant)
    plant.Finalize()
    rows = []
    for model, names in ((arm, UR10E_JOINT_NAMES), (hand, HAND_JOINT_NAMES)):
        for name in names:
            j = plant.GetJointByName(name, model)
            rows.append(
                dict(
                    model=plant.GetModelInstanceName(model),
                    joint=name,
                    lower_deg=float(np.degrees(j.position_lower_limits()[0])),
                    upper_deg=float(np.degrees(j.position_upper_limits()[0])),
                    actuated=any(
                        plant.get_joint_actuator(a).joint().index() == j.index()
                        for a in plant.GetJointActuatorIndices(model)
                    ),
                )
            )
    if args.json:
        print(json.dumps(dict(joints=rows, num_constraints=plant.num_constraints())))
        return 0
    print(f"{'model':<12} {'joint':<22} {'lower°':>8} {'upper°':>8}  actuated")
    for r in rows:
        print(
            f"{r['model']:<12} {r['joint']:<22} {r['lower_deg']:8.1f} "
            f"{r['upper_deg']:8.1f}  {'yes' if r['actuated'] else 'no (coupled)'}"
        )
    print(
        f"{len(rows)} joints; {plant.num_actuators()} actuators; "
        f"{plant.num_constraints()} coupler constraints (J1 follows J2)"
    )
    return 0


class _Parser(argparse.ArgumentParser):
    """Bad arguments as one line (which argument, what was wrong), exit 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="drake-vmc",
        description="Grasp planning by virtual model control for a Shadow Hand on "
        "a UR10e, with hydroelastic validation in Drake.",
    )
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    p = sub.add_parser("models", help="list the hand and arm joints as a table")
    p.add_argument("--json", action="store_true", help="print JSON instead")
    p.set_defaults(func=_cmd_models)
    from drake_vmc.cli import auto, grasp, sweep

    grasp.add_subcommands(sub)
    auto.add_subcommands(sub)
    sweep.add_subcommands(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    from drake_vmc.vmc.planner import PlanningError

    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as e:
        print(f"drake-vmc {args.command}: error: {e}", file=sys.stderr)
        return 2
    except PlanningError as e:
        print(f"drake-vmc {args.command}: planning failed: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except Exception as e:  # noqa: BLE001 - a one-line report instead of a traceback
        print(
            f"drake-vmc {args.command}: internal error: {type(e).__name__}: {e}",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
