"""Matplotlib figures of a plan and a trial, for notebooks and reports.

Each function draws on the given axes (a new figure when None) and returns
the figure, so that a notebook shows it and a script saves it.
"""

from __future__ import annotations

import numpy as np

from drake_vmc.station.verdict import DIGITS, GraspOutcome
from drake_vmc.vmc.plan import GraspPlan

FINGER_COLOURS = {
    "ff": "#1f77b4",
    "mf": "#ff7f0e",
    "rf": "#2ca02c",
    "lf": "#9467bd",
    "th": "#d62728",
    "palm": "#7f7f7f",
}


def _axes(ax):
    """The given axes and their figure, or a new 7 x 3 in figure's."""
    import matplotlib.pyplot as plt

    if ax is not None:
        return ax.figure, ax
    fig, ax = plt.subplots(figsize=(7, 3))
    return fig, ax


def plot_closure(plan: GraspPlan, ax=None, *, title: str | None = None):
    """Distance (mm) of each attractor's pad from the primitive's surface
    over the plan's closure (negative: squeezed inside; the pads settle at
    minus the squeeze depth). Solid: distal phalanges; dashed: middle;
    dotted: proximal."""
    from drake_vmc.vmc.digit_arrivals import attractor_depth_history

    fig, ax = _axes(ax)
    times, hist = attractor_depth_history(plan)
    style = {"distal": "-", "middle": "--", "proximal": ":"}
    for name, err in hist.items():
        digit, seg = name.split("_", 1)
        ax.plot(
            times,
            (err - plan.squeeze_depth) * 1e3,
            style.get(seg, "-"),
            color=FINGER_COLOURS.get(digit, "k"),
            lw=1.2,
            label=name if seg == "distal" else None,
        )
    ax.axhline(0.0, color="k", lw=0.6)
    ax.axhline(-plan.squeeze_depth * 1e3, color="k", lw=0.6, ls="--")
    ax.set_xlabel("virtual time (s)")
    ax.set_ylabel("pad to surface (mm)")
    ax.set_title(
        title or f"{plan.grasp_type.value}: closure (alpha={plan.params.alpha:g})"
    )
    ax.legend(fontsize=7, ncol=5, loc="upper right")
    ax.grid(alpha=0.3)
    return fig


def plot_trial(outcome: GraspOutcome, axes=None):
    """Rise and slip (mm) and tilt (deg) of the object over the trial, with
    the slip bound (10 mm) and the time the lift starts."""
    import matplotlib.pyplot as plt

    if axes is None:
        fig, axes = plt.subplots(2, 1, figsize=(7, 4.2), sharex=True)
    else:
        fig = axes[0].figure
    t = outcome.times
    slip = (
        np.linalg.norm(outcome.slip_history, axis=1)
        if outcome.slip_history.size
        else []
    )
    t_slip = t[len(t) - len(slip) :]
    a, b = axes
    a.plot(t, outcome.lift_history * 1e3, label="rise")
    a.plot(t_slip, np.asarray(slip) * 1e3, label="slip (from the lift)")
    a.axhline(10.0, color="r", lw=0.7, ls="--", label="slip bound")
    if len(t_slip):
        for ax in axes:
            ax.axvline(t_slip[0], color="k", lw=0.6, ls=":")
    a.set_ylabel("mm")
    a.legend(fontsize=7)
    a.set_title(f"{outcome.reason}: slip {outcome.slip * 1e3:.1f} mm")
    b.plot(t, outcome.tilt_history, color="#9467bd")
    b.set_ylabel("tilt (deg)")
    b.set_xlabel("time (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_grip(outcome: GraspOutcome, ax=None):
    """The hand's force on the object per digit over the trial (N)."""
    fig, ax = _axes(ax)
    f = outcome.digit_force_history
    t = outcome.times[: len(f)]
    for k, d in enumerate(DIGITS):
        if f.size and np.any(f[:, k] > 0):
            ax.plot(t, f[:, k], color=FINGER_COLOURS[d], label=d)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("force on the object (N)")
    ax.set_title("grip force per digit")
    ax.legend(fontsize=7, ncol=6)
    ax.grid(alpha=0.3)
    return fig


def primitive_edges(prim) -> list[np.ndarray]:
    """Polylines (k, 3) in W outlining a primitive: a cylinder's end circles
    and four sides, a sphere's three great circles, a box's twelve edges."""
    from drake_vmc.common.primitives import Cylinder, Sphere

    X = prim.X_WP
    th = np.linspace(0, 2 * np.pi, 49)
    lines = []
    if isinstance(prim, Cylinder):
        r, h = prim.radius, 0.5 * prim.length
        for z in (-h, h):
            lines.append(
                np.column_stack([r * np.cos(th), r * np.sin(th), np.full_like(th, z)])
            )
        for a in np.arange(4) * np.pi / 2:
            lines.append(
                np.array(
                    [
                        [r * np.cos(a), r * np.sin(a), -h],
                        [r * np.cos(a), r * np.sin(a), h],
                    ]
                )
            )
    elif isinstance(prim, Sphere):
        r, c, s, z = prim.radius, np.cos(th), np.sin(th), np.zeros_like(th)
        lines += [r * np.column_stack(v) for v in ((c, s, z), (c, z, s), (z, c, s))]
    else:
        h = prim.half_extents()
        corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T * h
        for i in range(8):
            for j in range(i + 1, 8):
                if np.sum(corners[i] != corners[j]) == 1:
                    lines.append(corners[[i, j]])
    return [X.multiply(line.T).T for line in lines]


def plot_sensed(
    points: np.ndarray, primitive=None, ax=None, *, title: str | None = None
):
    """A sensed cloud (N, 3; W) in 3D, with the outline of a primitive
    fitted to it (its ``X_WP`` in W) when given."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig = plt.figure(figsize=(5, 5))
        ax = fig.add_subplot(projection="3d")
    fig = ax.figure
    ax.scatter(*np.asarray(points).T, s=1, c="#1f77b4", alpha=0.6)
    if primitive is not None:
        for line in primitive_edges(primitive):
            ax.plot(*line.T, color="#d62728", lw=1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    lo, hi = np.min(points, axis=0), np.max(points, axis=0)
    c, r = 0.5 * (lo + hi), 0.6 * float(np.max(hi - lo))
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_title(title or "sensed points and the fitted primitive")
    return fig
