"""Screenshots of each notebook's key Meshcat view and of the main command's
replay, taken headless, written as small PNGs to docs/ (shown in the README).

    .venv/bin/python tools/screenshots.py [--out docs]

Needs Chromium (Debian: ``apt-get install chromium``) and, for the diagram
picture, Graphviz's ``dot`` (``apt-get install graphviz``). Each Meshcat
scene is written as static HTML and rendered by ``chromium --headless``
(software WebGL), wrapped in a timeout.
"""

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SIZE = "640,480"


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    sys.exit("screenshots: Chromium not found (Debian: apt-get install chromium)")


def shoot(html: Path, png: Path) -> None:
    """Renders ``html`` headless to ``png``."""
    cmd = [
        "timeout",
        "90",
        chromium(),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--enable-unsafe-swiftshader",
        "--hide-scrollbars",
        "--virtual-time-budget=10000",
        f"--window-size={SIZE}",
        f"--screenshot={png}",
        html.resolve().as_uri(),
    ]
    # Headless Chromium now and then hangs at start-up: one retry.
    for attempt in range(2):
        done = subprocess.run(cmd, capture_output=True)
        if done.returncode == 0:
            break
        if attempt:
            sys.exit(f"screenshots: chromium failed on {html}: {done.stderr[-500:]}")
    print(f"wrote {png} ({png.stat().st_size // 1024} KB)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    from pydrake.geometry import StartMeshcat
    from pydrake.math import RigidTransform

    from drake_vmc.common.meshcat_view import write_static_html
    from drake_vmc.common.primitives import Cylinder, FlatBox
    from drake_vmc.station.scenario import load_scenario
    from drake_vmc.station.trial import run_trial, validate_grasp
    from drake_vmc.vmc.planning import plan_grasp

    tmp = Path(tempfile.mkdtemp(prefix="drake_vmc_shots_"))
    meshcat = StartMeshcat()

    def scene(name: str) -> None:
        html = write_static_html(meshcat, tmp / f"{name}.html")
        shoot(html, out / f"{name}.png")
        meshcat.Delete()
        meshcat.DeleteRecording()

    # The README's main command: the default scenario's replay.
    run_trial(load_scenario(ROOT / "drake_vmc/scenarios/default.yaml"), meshcat=meshcat)
    scene("main_grasp")
    # 01 quickstart: the lateral pinch holding its box.
    box = plan_grasp(FlatBox(size=(0.025, 0.075, 0.075)))
    validate_grasp(box, meshcat=meshcat)
    scene("01_quickstart")
    # 02 virtual mechanism: the virtual hand on its primitive, terminals and
    # interface springs drawn.
    plan_grasp(Cylinder(radius=0.025, length=0.12), meshcat=meshcat, draw_springs=True)
    scene("02_virtual_mechanism")
    # 03 interactive: a plan on r = 2.75 cm on the r = 2.5 cm cylinder 1 cm
    # off (the translucent primitive shows where the plan expected it).
    plan = plan_grasp(Cylinder(radius=0.0275, length=0.12))
    validate_grasp(
        plan,
        Cylinder(radius=0.025, length=0.12),
        X_PO=RigidTransform([0.0, 0.01, 0.0]),
        meshcat=meshcat,
    )
    scene("03_interactive")
    # 04 compose: the station's diagram, drawn by Graphviz.
    if shutil.which("dot"):
        from drake_vmc.station.scenario import default_scenario
        from drake_vmc.station.station import MakeValidationStation

        dot = MakeValidationStation(default_scenario()).GetGraphvizString(max_depth=1)
        png = out / "04_compose_your_diagram.png"
        subprocess.run(
            ["dot", "-Tpng", "-Gdpi=60", "-o", str(png)],
            input=dot,
            text=True,
            check=True,
        )
        print(f"wrote {png} ({png.stat().st_size // 1024} KB)")
    else:
        print(
            "skipped the diagram: Graphviz's dot not found (apt-get install graphviz)"
        )
    # 05 experiments: the E1 figure of the committed results, when present.
    e1 = ROOT / "results" / "report" / "e1_size.png"
    if e1.exists():
        shutil.copy(e1, out / "05_experiments.png")
        print(f"copied {e1}")
    # 06 unknown object: one depth view and the cylinder fitted to it.
    shot_unknown_object(out / "06_unknown_object.png")
    return 0


def shot_unknown_object(png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np
    from pydrake.common.schema import Transform
    from pydrake.math import RigidTransform, RollPitchYaw

    from drake_vmc.common.primitives import Cylinder
    from drake_vmc.experiments.plots import plot_sensed
    from drake_vmc.objects.fitting import fit_primitive
    from drake_vmc.perception.cameras import CameraConfig
    from drake_vmc.perception.unknown_object import rest_on_support, true_placement
    from drake_vmc.station.scenario import ObjectSpec, PrimitiveSpec, ValidationScenario

    X_PO = RigidTransform(RollPitchYaw(0, 0, np.radians(25)), [0.03, -0.02, 0.0])
    truth = true_placement(
        ValidationScenario(
            primitive=PrimitiveSpec.of(Cylinder(radius=0.02, length=0.12)),
            object=ObjectSpec(X_PO=Transform(X_PO)),
        )
    )
    c = truth.sense(
        CameraConfig(),
    )
    fit = fit_primitive(c.points, normals=c.normals)
    fig = plot_sensed(
        c.points,
        rest_on_support(fit.primitive, c.support_plane_z),
        title="one depth view (2 mm noise) and the fitted cylinder",
    )
    fig.set_size_inches(6.4, 4.8)
    fig.savefig(png, dpi=100)
    print(f"wrote {png} ({png.stat().st_size // 1024} KB)")


if __name__ == "__main__":
    sys.exit(main())
