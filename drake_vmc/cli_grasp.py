"""The ``drake-vmc`` subcommands that build and run diagrams."""

from __future__ import annotations

import argparse
import time


def _cmd_demo(args: argparse.Namespace) -> int:
    import numpy as np
    from pydrake.geometry import MeshcatVisualizer
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from drake_vmc.meshcat_utils import get_meshcat, write_static_html
    from drake_vmc.models import AddUr10eWithHand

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
    q = plant.GetPositions(ctx)
    if not np.all(np.isfinite(q)):
        raise RuntimeError("simulation produced non-finite positions")
    print(f"simulated {args.duration:.2f} s in {wall:.2f} s wall")
    if args.html:
        print(f"wrote Meshcat replay {write_static_html(meshcat, args.html)}")
    return 0


def add_subcommands(sub, positive) -> None:
    p = sub.add_parser("demo", help="load the UR10e + hand and step a short simulation")
    p.add_argument("--duration", type=positive("--duration"), default=0.5)
    p.add_argument("--html", help="write a Meshcat HTML replay to this file")
    p.set_defaults(func=_cmd_demo)
