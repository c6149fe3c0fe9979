"""``drake-vmc auto``: grasp an object the system has never seen, from a
simulated depth camera (``perception.grasp_unknown_object``); a mesh is
found on a plain table by default (``--support table``), the published
stands on request (``--support stand``)."""

from __future__ import annotations

import argparse
import dataclasses
import json

from drake_vmc.cli.args import (
    add_choice_arg,
    add_html_arg,
    add_mass_arg,
    integer,
    number,
    write_output,
)
from drake_vmc.cli.grasp import (
    add_pose_error_args,
    add_size_args,
    pose_error,
    primitive_from_args,
)
from drake_vmc.common.limits import MAX_DEPTH_NOISE, MAX_VIEWS


def _scenario_from_args(args: argparse.Namespace):
    from pydrake.common.schema import Transform

    from drake_vmc.station.scenario import ObjectSpec, PrimitiveSpec, ValidationScenario

    if args.object_mesh:
        if args.shape is not None:
            raise ValueError("give either --object-mesh or --object, not both")
        return ValidationScenario(
            object=ObjectSpec(kind="mesh", mesh=args.object_mesh, mass=args.object_mass)
        )
    if args.shape is None:
        raise ValueError(
            "give the object: --object-mesh FILE, or --object cylinder|sphere|box "
            "with its sizes"
        )
    return ValidationScenario(
        primitive=PrimitiveSpec.of(primitive_from_args(args)),
        object=ObjectSpec(
            kind="primitive", mass=args.object_mass, X_PO=Transform(pose_error(args))
        ),
    )


def _cmd_auto(args: argparse.Namespace) -> int:
    from drake_vmc.common.meshcat_view import get_meshcat
    from drake_vmc.perception.cameras import CameraConfig, NoGraspError
    from drake_vmc.perception.unknown_object import (
        grasp_unknown_mesh,
        grasp_unknown_object,
    )

    scenario = _scenario_from_args(args)
    camera = CameraConfig.load(args.camera_config) if args.camera_config else None
    given = {
        k: getattr(args, k)
        for k in ("views", "noise", "dropout", "seed")
        if getattr(args, k) is not None
    }
    camera = dataclasses.replace(camera or CameraConfig(), **given)
    meshcat = get_meshcat() if args.html else None
    support = args.support or ("table" if args.object_mesh else "stand")
    if support == "table" and not args.object_mesh:
        raise ValueError(
            "--support table finds a mesh where it came to rest on the table: give "
            "--object-mesh (a primitive object is placed as its grasp wants it)"
        )
    try:
        if args.object_mesh:
            got = grasp_unknown_mesh(
                args.object_mesh,
                camera,
                mass=args.object_mass,
                meshcat=meshcat,
                strategy=args.choice,
                disposition=support,
                seed=camera.seed,
            )
        else:
            got = grasp_unknown_object(scenario, camera, meshcat=meshcat)
    except NoGraspError as e:
        d = dict(success=False, reason="no_grasp", detail=str(e))
        print(json.dumps(d, indent=2) if args.json else f"no grasp suits it: {e}")
        return 0
    d = got.to_dict()
    if args.json:
        print(json.dumps(d, indent=2))
        return _write_replay(args, meshcat)
    o = got.outcome
    f = d["fitted_primitive"]
    e = got.error
    verdict = "HELD" if o.success else f"FAILED ({o.reason})"
    sizes = {
        k: round(v, 4) if isinstance(v, float) else v
        for k, v in f.items()
        if k not in ("kind", "X_WP")
    }
    if got.rest is not None:
        print(
            f"found on the table in its resting pose {got.rest['index']} "
            f"(probability {got.rest['probability']:.3f})"
        )
    print(
        f"saw {got.cloud.num_points} points in {len(got.cloud.X_WD)} view(s) "
        f"({got.sense_wall_time:.2f} s); fitted a {f['kind']} "
        f"{sizes} "
        f"({got.fit_wall_time:.2f} s): {got.fit.reason}"
    )
    if e["truth_kind"]:
        print(
            f"against the truth ({e['truth_kind']}): size "
            f"{e['size_m'] * 1e3:.1f} mm, centre {e['centre_m'] * 1e3:.1f} mm off"
        )
    else:
        print("against the truth: no graspable primitive fits the whole mesh")
    if o.reason in ("diverged", "unreachable"):
        print(f"{got.grasp_type.value}: {verdict} {o.detail}")
    else:
        print(
            f"{got.grasp_type.value}: {verdict}; slip {o.slip * 1e3:.1f} mm, rise "
            f"{o.lift * 100:.1f} cm, grip {o.grip_force:.1f} N"
        )
    for w in o.warnings:
        print(f"warning: {w}")
    return _write_replay(args, meshcat)


def _write_replay(args: argparse.Namespace, meshcat) -> int:
    from drake_vmc.common.meshcat_view import write_static_html

    if not args.html:
        return 0
    if not write_output(
        "--html", args.html, lambda: write_static_html(meshcat, args.html)
    ):
        return 2
    if not args.json:
        print(f"wrote Meshcat replay {args.html}")
    return 0


def add_subcommands(sub) -> None:
    p = sub.add_parser(
        "auto",
        help="sense an unknown object with a depth camera, fit its primitive, "
        "plan and validate a grasp",
    )
    p.add_argument("--object-mesh", help="the object as an .obj/.stl mesh (m)")
    p.add_argument(
        "--object",
        dest="shape",
        choices=["cylinder", "sphere", "box"],
        help="a primitive object, with its sizes:",
    )
    add_size_args(p)
    add_mass_arg(p)
    add_choice_arg(p)
    add_pose_error_args(
        p,
        "a primitive object's displacement from where its grasp places it (m)",
        "and its rotation, roll pitch yaw (deg)",
    )
    p.add_argument(
        "--camera-config",
        help="YAML file of CameraConfig (the flags below override it)",
    )
    p.add_argument(
        "--noise",
        type=number("--noise", positive=False, lo=0.0, hi=MAX_DEPTH_NOISE, unit="m"),
        help="depth noise std (m, default 0.002)",
    )
    p.add_argument(
        "--dropout",
        type=number("--dropout", positive=False, lo=0.0, hi=0.9),
        help="fraction of depth pixels lost (default 0.02)",
    )
    p.add_argument(
        "--views", type=integer("--views", 1, MAX_VIEWS), help="cameras (default 1)"
    )
    p.add_argument(
        "--support",
        choices=("table", "stand"),
        help="where the object is: table (a mesh found lying on a plain table in "
        "a resting pose drawn by --seed, cameras fixed on the workspace; the "
        "default for --object-mesh) or stand (the published evaluation's "
        "fixtures, the camera aimed at the object; the default for --object)",
    )
    p.add_argument(
        "--seed",
        type=int,
        help="seed of the depth noise and, on the table, of the resting pose "
        "(default 0)",
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    add_html_arg(p)
    p.set_defaults(func=_cmd_auto)
