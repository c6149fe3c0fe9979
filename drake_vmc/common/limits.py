"""What the physics and the hardware allow: the bounds every numeric input
is checked against, each with its reason, and one check that names the
input, the value and the range.

Sizes of primitives are bounded in ``primitives`` (a hand-sized object),
steps and gains in the configs that own them.
"""

from __future__ import annotations

import math

# kg; the heaviest object a trial takes: the UR10e carries 12.5 kg at its
# flange, of which the Shadow Hand and its forearm are about 4.3 kg.
MAX_OBJECT_MASS = 8.0
# m; the largest pose error of the object along each axis: farther than
# the hand's own span from where the plan expects it, no finger reaches it.
MAX_OFFSET = 0.3
# deg; the largest turn about each axis (a whole turn either way).
MAX_ROTATION_DEG = 360.0
# m; the largest depth noise (std) of a simulated camera: a depth sensor at
# arm's length is good to a few millimetres, and with 1 cm of noise no
# graspable shape is left in the cloud.
MAX_DEPTH_NOISE = 0.01
# pixels; a simulated depth image's side at most (a depth sensor's is 1280
# or less), and cameras at most: what bounds the cloud a fit is made from.
MAX_IMAGE_SIDE = 2048
MAX_VIEWS = 8
# m; a mesh's largest extent: at least 5 mm (a hand grasps nothing
# smaller), at most 1 m (the hand spans 20 cm; a mesh in millimetres reads
# a thousand times too large).
MESH_MIN_EXTENT = 0.005
MESH_MAX_EXTENT = 1.0


def check_range(
    name: str, value, lo: float, hi: float, unit: str = "", *, lo_open: bool = False
) -> float:
    """``value`` as a float when finite and within [lo, hi] (``lo_open``:
    (lo, hi]); else ValueError naming ``name``, the value and the range."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    low_ok = v > lo if lo_open else v >= lo
    if not math.isfinite(v) or not low_ok or v > hi:
        left = "(" if lo_open else "["
        u = f" {unit}" if unit else ""
        raise ValueError(f"{name} must be in {left}{lo:g}, {hi:g}]{u}, got {value!r}")
    return v
