"""The ``drake-vmc`` subcommands that build and run diagrams."""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

from drake_vmc.cli.args import (
    add_choice_arg,
    add_html_arg,
    add_mass_arg,
    add_view_args,
    number,
    output_file,
    output_folder,
    write_output,
)
from drake_vmc.common.limits import MAX_OFFSET, MAX_ROTATION_DEG


def primitive_from_args(args: argparse.Namespace, prefix: str = ""):
    """The primitive named by ``args.shape`` with sizes from the CLI flags."""
    from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere

    get = lambda name: getattr(args, prefix + name, None)  # noqa: E731
    flag = "--" + prefix.replace("_", "-")
    if args.shape == "cylinder":
        if get("radius") is None or get("length") is None:
            raise ValueError(f"cylinder needs {flag}radius and {flag}length (m)")
        return Cylinder(radius=get("radius"), length=get("length"))
    if args.shape == "sphere":
        if get("radius") is None:
            raise ValueError(f"sphere needs {flag}radius (m)")
        return Sphere(radius=get("radius"))
    if get("size") is None:
        raise ValueError(f"box needs {flag}size X Y Z (full edge lengths, m)")
    return FlatBox(size=tuple(get("size")))


def add_size_args(p: argparse.ArgumentParser) -> None:
    """--radius, --length, --size: a primitive's sizes (``primitive_from_args``)."""
    p.add_argument("--radius", type=number("--radius"), help="m")
    p.add_argument("--length", type=number("--length"), help="m (cylinder)")
    p.add_argument(
        "--size",
        type=number("--size"),
        nargs=3,
        metavar=("X", "Y", "Z"),
        help="full edge lengths of a box (m)",
    )


def add_pose_error_args(
    p: argparse.ArgumentParser, offset_help: str, rotate_help: str
) -> None:
    """--offset DX DY DZ (m) and --rotate RX RY RZ (deg): an object's pose
    error (``pose_error``)."""
    for flag, metavar, text, bound, unit in (
        ("--offset", ("DX", "DY", "DZ"), offset_help, MAX_OFFSET, "m"),
        ("--rotate", ("RX", "RY", "RZ"), rotate_help, MAX_ROTATION_DEG, "deg"),
    ):
        p.add_argument(
            flag,
            type=number(flag, positive=False, lo=-bound, hi=bound, unit=unit),
            nargs=3,
            default=[0, 0, 0],
            metavar=metavar,
            help=text,
        )


def pose_error(args: argparse.Namespace):
    """X_PO from --offset and --rotate (roll pitch yaw, degrees)."""
    import numpy as np
    from pydrake.math import RigidTransform, RollPitchYaw

    return RigidTransform(
        RollPitchYaw(np.radians(args.rotate)), np.asarray(args.offset, dtype=float)
    )


def _add_export_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--export",
        type=output_folder("--export"),
        metavar="DIR",
        help="write the hand's and the arm's trajectories (ROS 2 JointTrajectory "
        "YAML, JSON, CSV) and the grasp and pre-grasp poses (PoseStamped) here",
    )


def _add_primitive_args(p: argparse.ArgumentParser, *, optional: bool = False):
    p.add_argument(
        "shape",
        choices=["cylinder", "sphere", "box"],
        nargs="?" if optional else None,
        help="the primitive to plan on",
    )
    add_size_args(p)
    p.add_argument(
        "--grasp-type",
        help="medium_wrap, power_sphere or lateral_pinch (default: the "
        "primitive's pairing); tip_pinch takes a box on the table from above "
        "(its size: height, pinched width, length)",
    )
    p.add_argument(
        "--params", help="YAML file of GraspParams (overrides the grasp's defaults)"
    )


def _grasp_params(args, primitive):
    """GraspParams from --params: the fields given override the grasp's
    Table I defaults."""
    from drake_vmc.common.grasps import GraspParams, resolve_grasp_type

    if not args.params:
        return None
    g = resolve_grasp_type(primitive, args.grasp_type)
    return GraspParams.load(args.params, defaults=GraspParams.default(g))


def _export(args: argparse.Namespace, scenario, plan) -> bool:
    """Writes the grasp's trajectories and poses into ``--export`` (see
    ``station.export``); False (with one line said) when it cannot."""
    import sys

    from drake_vmc.station.export import export_grasp, write_export
    from drake_vmc.station.setup import resolve_station

    if plan is None or scenario.hand_reference != "plan":
        print(
            "drake-vmc: error: --export needs a replayed plan (not --online or a "
            "scenario's own references)",
            file=sys.stderr,
        )
        return False
    grasp = export_grasp(resolve_station(scenario, plan))
    ok = write_output("--export", args.export, lambda: write_export(grasp, args.export))
    if ok and not args.json:
        print(
            f"wrote the hand's and the arm's trajectories and the grasp poses to "
            f"{args.export} (closure {grasp.close_time:.2f} s, "
            f"{grasp.phases.end:.2f} s in all)"
        )
    return ok


def _cmd_plan(args: argparse.Namespace) -> int:
    from drake_vmc.common.meshcat_view import get_meshcat, write_static_html
    from drake_vmc.vmc.planner_config import PlannerConfig
    from drake_vmc.vmc.planning import plan_grasp

    primitive = primitive_from_args(args)
    params = _grasp_params(args, primitive)
    config = PlannerConfig.load(args.planner_config) if args.planner_config else None
    meshcat = get_meshcat() if (args.meshcat or args.html) else None
    plan = plan_grasp(
        primitive, args.grasp_type, params, config=config, meshcat=meshcat
    )
    d = plan.to_dict()
    if args.json:
        print(json.dumps(d, indent=2))
    else:
        print(
            f"{d['grasp_type']}: {'converged' if plan.converged else 'NOT converged'} "
            f"after {plan.closure_duration:.1f} s closure (virtual) and "
            f"{plan.settle_iterations} Newton steps of settling, "
            f"{plan.wall_time:.2f} s wall; squeeze {plan.squeeze_depth * 1e3:.1f} mm, "
            f"deepest entry {plan.max_penetration * 1e3:.1f} mm"
        )
        for name, q in d["q_final"].items():
            print(f"  {name:<8} {q:+.3f} rad")
    ok = True
    if args.out:
        ok &= write_output("--out", args.out, lambda: plan.save(args.out))
    if args.html:
        ok &= write_output(
            "--html", args.html, lambda: write_static_html(meshcat, args.html)
        )
    if args.export:
        from drake_vmc.station.trial import grasp_scenario

        ok &= _export(args, grasp_scenario(plan), plan)
    if not args.json:
        if args.out and ok:
            print(f"wrote {args.out}")
        if args.html and ok:
            print(f"wrote Meshcat replay {args.html}")
    if args.meshcat and not args.html:
        input(f"Meshcat at {meshcat.web_url()} — press Enter to exit ")
    return 0 if ok else 2


def _object_from_args(args: argparse.Namespace, primitive):
    """The real object: a mesh, a primitive with the --object-* sizes (the
    others the primitive's), or None (the primitive itself)."""
    from drake_vmc.station.scenario import ObjectSpec

    if args.object_mesh:
        spec = ObjectSpec(kind="mesh", mesh=args.object_mesh, mass=args.object_mass)
    elif any(
        getattr(args, f"object_{k}") is not None for k in ("radius", "length", "size")
    ):
        spec = ObjectSpec(
            kind="primitive",
            radius=args.object_radius,
            length=args.object_length,
            size=args.object_size,
        )
    else:
        return None
    return spec.make(primitive)


def _trial_from_args(args: argparse.Namespace, meshcat):
    """(outcome, plan or None, grasp type, shape) of the trial the flags or
    the --scenario file describe."""

    from drake_vmc.common.primitives import Cylinder
    from drake_vmc.station.scenario import SupportSpec, ValidationConfig, load_scenario
    from drake_vmc.station.trial import primitive_scenario, run_trial

    if args.scenario:
        scenario = load_scenario(args.scenario)
        outcome = run_trial(scenario, meshcat=meshcat)
        g = scenario.grasp_type or scenario.primitive.kind
        return outcome, None, g, scenario.primitive.kind, scenario
    if args.shape is None and args.object_mesh:
        # No primitive: fit one to the mesh.
        from drake_vmc.objects.mesh_grasp import grasp_mesh

        config = (
            ValidationConfig.load(args.validation_config)
            if args.validation_config
            else None
        )
        if args.support not in ("auto", "stand", "table"):
            raise ValueError(
                "with --object-mesh, --support is stand (the published "
                "evaluation's fixtures, the default) or table (found on a plain "
                f"table in a resting pose drawn by --seed), got {args.support!r}"
            )
        got = grasp_mesh(
            args.object_mesh,
            mass=args.object_mass,
            config=config,
            meshcat=meshcat,
            strategy=args.choice,
            disposition="table" if args.support == "table" else "stand",
            seed=args.seed,
        )
        if got.plan is None:  # no grasp suits it
            return got.outcome, None, "", "mesh", None
        args.fit = got.fit
        args.presented = got.presentation.how
        args.choice = got.presentation.choice
        g = got.plan.grasp_type.value
        return got.outcome, got.plan, g, got.fit.kind, got.scenario
    if args.shape is None:
        raise ValueError(
            "give a primitive (cylinder, sphere or box), --object-mesh or --scenario"
        )
    primitive = primitive_from_args(args)
    obj = _object_from_args(args, primitive)
    X_PO = pose_error(args)
    config = (
        ValidationConfig.load(args.validation_config)
        if args.validation_config
        else None
    )
    support = SupportSpec(kind=args.support)
    if args.support == "lying" and not isinstance(primitive, Cylinder):
        raise ValueError(
            f"--support lying holds a lying cylinder; the primitive is a {args.shape}"
        )
    from drake_vmc.common.grasps import resolve_grasp_type
    from drake_vmc.station.setup import resolve_plan
    from drake_vmc.vmc.placement import default_params

    g = resolve_grasp_type(primitive, args.grasp_type)
    params = _grasp_params(args, primitive) or default_params(primitive, g)
    scenario = primitive_scenario(
        primitive,
        obj,
        X_PO=X_PO,
        config=config,
        support=support,
        object_mass=None if args.object_mesh else args.object_mass,
        grasp_type=g.value,
        params=params,
        hand_reference="online" if args.online else "plan",
    )
    # Planned as the scenario's own planning plans it: the hand placed for
    # its support, and a table the grasp comes down to in the mechanism.
    plan = resolve_plan(dataclasses.replace(scenario, hand_reference="plan")).plan
    outcome = run_trial(scenario, plan=plan, meshcat=meshcat)
    return outcome, plan, plan.grasp_type.value, args.shape, scenario


def _cmd_grasp(args: argparse.Namespace) -> int:
    from drake_vmc.common.meshcat_view import get_meshcat, write_static_html

    meshcat = get_meshcat() if (args.meshcat or args.html) else None
    outcome, plan, grasp_type, shape, scenario = _trial_from_args(args, meshcat)
    d = dict(grasp_type=grasp_type, **outcome.to_dict())
    d["plan_wall_s"] = outcome.plan_wall_time
    d["plan_converged"] = plan.converged if plan is not None else None
    d["online"] = bool(args.online)
    fit = getattr(args, "fit", None)
    if fit is not None:
        d["fitted_primitive"] = fit.to_dict()
        d["presented"] = args.presented
        # The chosen candidate and the runner-ups with their terms.
        d["choice"] = getattr(args, "choice", None)
    if args.json:
        print(json.dumps(d, indent=2))
    else:
        verdict = "HELD" if outcome.success else f"FAILED ({outcome.reason})"
        if outcome.reason == "no_grasp":
            print(f"no grasp suits the object: {outcome.detail}")
        elif outcome.reason in ("diverged", "unreachable"):
            print(f"{grasp_type} on {shape}: {verdict} {outcome.detail}")
        else:
            print(
                f"{grasp_type} on {shape}: {verdict}; slip "
                f"{outcome.slip * 1e3:.1f} mm, tilt {outcome.tilt_deg:.1f} deg, "
                f"rise {outcome.lift * 100:.1f} cm, grip {outcome.grip_force:.1f} N, "
                f"peak finger torque {outcome.max_finger_torque:.2f} N·m, "
                f"approach moved it {outcome.approach_displacement * 1e3:.1f} mm, "
                f"contacts {outcome.contacts}"
            )
        if fit is not None:
            print(f"fitted primitive: {fit.reason}; presented {args.presented}")
            choice = getattr(args, "choice", None)
            if choice and choice.get("chosen"):
                n = len(choice["candidates"])
                print(
                    f"chosen among {n} candidates: {choice['chosen']['label']} "
                    f"(cost {choice['chosen']['cost']:.3g}; "
                    f"{choice['choice_wall_s']:.2f} s)"
                )
        if outcome.reason != "no_grasp":
            print(
                f"plan {outcome.plan_wall_time:.2f} s wall; validation "
                f"{outcome.sim_time:.1f} s simulated in {outcome.wall_time:.2f} s "
                "wall"
            )
        for w in outcome.warnings:
            print(f"warning: {w}")
    ok = not args.html or write_output(
        "--html", args.html, lambda: write_static_html(meshcat, args.html)
    )
    if args.html and ok and not args.json:
        print(f"wrote Meshcat replay {args.html}")
    if args.export:
        ok &= _export(args, scenario, plan)
    if args.meshcat and not args.html:
        input(f"Meshcat at {meshcat.web_url()} — press Enter to exit ")
    return 0 if ok else 2


def _cmd_demo(args: argparse.Namespace) -> int:
    import numpy as np
    from pydrake.geometry import MeshcatVisualizer
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from drake_vmc.common.meshcat_view import get_meshcat, write_static_html
    from drake_vmc.common.robots import AddUr10eWithHand

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.005, discrete_contact_approximation="sap"),
        builder,
    )
    arm, hand = AddUr10eWithHand(plant)
    plant.Finalize()
    meshcat = get_meshcat()
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ctx = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(ctx, arm, np.array([0, -1.2, 1.5, -1.9, -1.57, 0.0]))
    meshcat.StartRecording()
    t0 = time.perf_counter()
    simulator.AdvanceTo(args.duration)
    wall = time.perf_counter() - t0
    meshcat.StopRecording()
    meshcat.PublishRecording()
    if not np.all(np.isfinite(plant.GetPositions(ctx))):
        raise RuntimeError("simulation produced non-finite positions")
    print(f"simulated {args.duration:.2f} s in {wall:.2f} s wall")
    if args.html:
        print(f"wrote Meshcat replay {write_static_html(meshcat, args.html)}")
    return 0


def add_subcommands(sub) -> None:
    p = sub.add_parser("plan", help="plan a grasp on a primitive by VMC")
    _add_primitive_args(p)
    p.add_argument("--planner-config", help="YAML file of PlannerConfig")
    p.add_argument("--json", action="store_true", help="print the plan as JSON")
    p.add_argument(
        "--out", type=output_file("--out"), help="write the plan to this .npz file"
    )
    _add_export_arg(p)
    add_view_args(p)
    p.set_defaults(func=_cmd_plan)
    p = sub.add_parser("grasp", help="plan a grasp and validate it in simulation")
    _add_primitive_args(p, optional=True)
    p.add_argument(
        "--scenario",
        help="a ValidationScenario YAML file (instead of the primitive and flags)",
    )
    p.add_argument("--validation-config", help="YAML file of ValidationConfig")
    _add_export_arg(p)
    g = p.add_argument_group("the real object (default: the primitive itself)")
    g.add_argument("--object-radius", type=number("--object-radius"), help="m")
    g.add_argument("--object-length", type=number("--object-length"), help="m")
    g.add_argument(
        "--object-size",
        type=number("--object-size"),
        nargs=3,
        metavar=("X", "Y", "Z"),
        help="m",
    )
    g.add_argument(
        "--object-mesh",
        help="an .obj/.stl mesh (collision: the mesh itself, non-convex); without "
        "a primitive, one is fitted to it (an open container that none fits "
        "whole: its rim)",
    )
    add_mass_arg(g)
    add_choice_arg(g)
    add_pose_error_args(
        p,
        "object position error in the primitive frame (m)",
        "object rotation error, roll pitch yaw (deg)",
    )
    p.add_argument(
        "--online",
        action="store_true",
        help="stream references from the planner while the hand moves",
    )
    p.add_argument(
        "--support",
        default="auto",
        help="what the object rests on: auto (the grasp's), table (the power "
        "sphere's and the tip pinch's fingers stop on it), post, "
        "pedestal, lying (a cylinder lying on end cradles, wrapped from the "
        "top), pedestal_top (a box on edge, pinched at its top edge from "
        "above) or pedestal_flat (a box lying flat, pinched at its "
        "overhanging edge); with --object-mesh: stand (the published "
        "fixtures, as auto) "
        "or table (found lying on a plain table in a resting pose drawn by "
        "--seed, its grasp chosen among the table's, the fingers stopping on "
        "the table)",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="with --object-mesh --support table: the seed of its resting pose",
    )
    p.add_argument("--json", action="store_true", help="print the outcome as JSON")
    add_view_args(p)
    p.set_defaults(func=_cmd_grasp)
    p = sub.add_parser("demo", help="load the UR10e + hand and step a short simulation")
    p.add_argument("--duration", type=number("--duration"), default=0.5)
    add_html_arg(p)
    p.set_defaults(func=_cmd_demo)
