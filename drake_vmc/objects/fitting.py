"""A shape primitive fitted to an object's surface points.

``fit_primitive(points)`` fits a sphere, a cylinder and a box to surface
points of an object (metres, any frame F; sampled from a mesh, or from a
depth camera), chooses the primitive whose grasp suits the object, and
reports the residuals of all three, the runner-up and an uncertainty of the
chosen size and pose.

Estimation (robust, no assumption that the object is axis aligned):

- points off the surface (stray returns) dropped by a statistical outlier
  filter (``surface_points``);
- normals, when not given, from the principal axes of each point's 16
  nearest neighbours (scipy's cKDTree), more when the points are noisy
  (``NORMAL_FLATNESS``), turned away from the centroid;
- sphere: RANSAC on four-point algebraic fits, then scipy's
  ``least_squares`` with a soft-L1 loss on the geometric residual
  ``|p - c| - R``;
- cylinder: the axis is the direction the surface normals are most
  perpendicular to (RANSAC on cross products of normal pairs, scored by the
  points whose normal lies within 10 degrees of perpendicular), then a
  soft-L1 ``least_squares`` of axis, centre and radius on those points; the
  length from the 1-99 % span along the axis;
- box: the orientation from the dominant normal directions (the most
  populated one, refined to its normals' principal direction, then the
  most populated perpendicular to it), each face at the median of the
  points whose normal is along its axis, or, unseen, at the 1-99 % span.

The soft-L1 scale and the RANSAC inlier bound are ``max(2 mm, 2 % of the
object's extent)``: a depth camera's 2 mm noise stays an inlier, a handle
or a spout does not.

Choice (our rule; the published work chose by hand from the dimensions):
the residual of each fit is its RMS geometric distance, its *score* that
RMS over the point spread; a fit is *graspable* when its size suits its
grasp (``GRASPABLE``; a cylinder at least ``WRAP_MIN_LENGTH`` long); the
graspable fit with the lowest score wins, ties within 25 % going to the
simpler shape (sphere, then cylinder, then box), so that a slightly noisy
ball is a ball. A flat object is a flat box (pinched by an edge); an
elongated one a cylinder (wrapped across its narrow part).

Where no shape fits graspably (a lumpy toy, a bolt's head, or one view of
an object, whose flat face a free sphere fits with a radius of metres), an
object no larger than the largest graspable ball is that ball: the sphere
fit with its radius at most half the object's largest extent. From one
view (``one_view``: a camera's cloud, a cap of the object) the free
sphere is the least reliable fit, and the spanning ball stands for it
wherever it is not graspable, whatever else fits: a fit the camera's
choice tries, the chosen shape staying the best graspable one. The power
sphere's fingers close on a ball; one that spans the object encloses what
they close on, and the published mapping sends such near-isotropic
objects to the sphere grasp. An object larger than that ball (a plate, a
6 cm-thick book) stays ungraspable.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_vmc.common.primitives import Sphere
from drake_vmc.objects.point_clouds import _surface_points, estimate_normals
from drake_vmc.objects.shape_fits import (
    FitError,
    _box,
    _cylinder,
    _enclosing_sphere,
    _sphere,
)

# Graspable sizes (m): sphere radius, cylinder radius, box half-thickness
# (with the other two half-extents at least FLAT times it: the published
# set's thickest box, 4.5 x 7.5 x 7.5 cm, is flat by 1.67).
GRASPABLE = {
    "sphere": (0.015, 0.055),
    "cylinder": (0.005, 0.045),
    "box": (0.001, 0.025),
}
FLAT = 1.5
# A cylinder shorter than this (m) is not wrapped: standing on a table, the
# wrap's four fingers (8.5 cm across) reach below its bottom while the hand
# stays 2 cm below its top, and the little finger meets the table. An
# object that short is about as tall as it is wide; it goes to the sphere
# grasp, from the top, as the published mapping sends near-isotropic
# objects.
WRAP_MIN_LENGTH = 0.07
# A ball fitted smaller than this (m) is planned on a sphere of this radius,
# the smallest planning sphere of the published experiments: the power
# sphere planned on its own 2 cm ball drops it (the virtual fingers close
# past it), while the 3 cm plan holds smaller balls too (E1).
SPHERE_PLAN_MIN_RADIUS = 0.03
SIMPLER_FIRST = ("sphere", "cylinder", "box")
TIE = 1.25
MIN_POINTS = 30
FIT_SAMPLE = 1500


@dataclasses.dataclass
class ShapeFit:
    """One shape's fit: the primitive (its ``X_WP`` in the points' frame),
    the RMS and median geometric residual (m), the fraction of points
    within the inlier bound, the score that ranks it and whether its size
    is graspable."""

    kind: str
    # None when the fitted size is outside what a primitive may be (the
    # object is then not graspable as this shape).
    primitive: object | None
    # Radius, or a box's half-thickness (m), and the centre in F (m).
    size: float
    centre: np.ndarray
    rms: float
    median: float
    inlier_fraction: float
    score: float
    graspable: bool
    # One standard deviation of the size (m), of the centre (m) and of the
    # axis (rad) from the fit's Jacobian (NaN where it does not apply).
    size_std: float = float("nan")
    centre_std: float = float("nan")
    axis_std: float = float("nan")


@dataclasses.dataclass
class PrimitiveFit:
    """The chosen primitive and the report of the fit."""

    kind: str
    primitive: object
    fits: dict
    runner_up: str
    reason: str

    @property
    def chosen(self) -> ShapeFit:
        return self.fits[self.kind]

    def to_dict(self) -> dict:
        def one(f: ShapeFit) -> dict:
            p = f.primitive
            d = dict(
                kind=f.kind,
                size_m=f.size,
                rms_m=f.rms,
                median_m=f.median,
                inlier_fraction=f.inlier_fraction,
                score=f.score,
                graspable=f.graspable,
                centre_m=np.asarray(f.centre).tolist(),
                size_std_m=_num(f.size_std),
                centre_std_m=_num(f.centre_std),
                axis_std_rad=_num(f.axis_std),
            )
            if p is None:
                return d
            if f.kind == "box":
                d["box_size_m"] = list(p.size)
                d["thin_axis"] = p.X_WP.rotation().col(p.thin_axis).tolist()
            if f.kind == "cylinder":
                d["length_m"] = p.length
                d["axis"] = p.X_WP.rotation().col(2).tolist()
            return d

        return dict(
            kind=self.kind,
            runner_up=self.runner_up,
            reason=self.reason,
            fits={k: one(f) for k, f in self.fits.items()},
        )


def _num(v: float):
    return None if not np.isfinite(v) else float(v)


def _graspable(kind: str, prim) -> bool:
    if prim is None:
        return False
    lo, hi = GRASPABLE[kind]
    if kind == "box":
        h = prim.half_extents()
        t = prim.half_thickness
        others = np.delete(h, prim.thin_axis)
        return lo <= t <= hi and bool(np.all(others >= FLAT * t))
    if kind == "cylinder":
        long_enough = prim.length >= max(prim.radius, WRAP_MIN_LENGTH)
        return lo <= prim.radius <= hi and long_enough
    return lo <= prim.radius <= hi


def fit_primitive(
    points,
    *,
    normals=None,
    kind: str | None = None,
    seed: int = 0,
    enclose: bool = True,
    one_view: bool = False,
) -> PrimitiveFit:
    """Fits sphere, cylinder and box to ``points`` ((N, 3), m, any frame F)
    and chooses one (``kind`` forces it). The primitive's ``X_WP`` is its
    pose in F. Where no shape fits graspably and ``enclose``, the object
    is the ball that spans it when a graspable ball can (see the module
    docstring); with ``one_view`` (the points one camera sees), that ball
    stands for the sphere in ``fits`` wherever the free sphere is not
    graspable (the chosen shape unchanged). Raises FitError on too few or
    non-finite points, or when no shape is graspable (with each fit's
    size)."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise FitError(f"points must be an (N, 3) array, got shape {p.shape}")
    finite = np.all(np.isfinite(p), axis=1)
    p = p[finite]
    if len(p) < MIN_POINTS:
        raise FitError(
            f"points: {len(p)} finite points, a fit needs at least {MIN_POINTS}"
        )
    if kind is not None and kind not in SIMPLER_FIRST:
        raise FitError(f"kind must be None or one of {SIMPLER_FIRST}, got {kind!r}")
    if normals is not None:
        n_all = np.asarray(normals, dtype=float)
        if n_all.shape != finite.shape + (3,):
            raise FitError(
                f"normals must be an (N, 3) array like the points, got shape "
                f"{n_all.shape}"
            )
        n_all = n_all[finite]
    rng = np.random.default_rng(seed)
    # The fits run on at most FIT_SAMPLE of the points (a random subset):
    # 1500 surface points fix a primitive's few parameters to a fraction of
    # the noise, and the cost grows with every point. Of those, the points
    # off the surface are dropped (their neighbours taken from all).
    sel = (
        np.sort(rng.choice(len(p), FIT_SAMPLE, replace=False))
        if len(p) > FIT_SAMPLE
        else np.arange(len(p))
    )
    on_surface, bound = _surface_points(p, at=sel)
    sel = sel[on_surface]
    if len(sel) < MIN_POINTS:
        raise FitError(
            f"points: {len(sel)} on a surface of the {min(len(p), FIT_SAMPLE)} "
            f"fitted (of {int(finite.sum())} finite), a fit needs at least "
            f"{MIN_POINTS}"
        )
    # The object's extent: of all the points within the off-surface
    # distance of the kept sample's bounds (a stray point outside the
    # sample is as far from it as from the surface).
    lo, hi = p[sel].min(axis=0) - bound, p[sel].max(axis=0) + bound
    near = p[np.all((p >= lo) & (p <= hi), axis=1)]
    extent = float(np.linalg.norm(near.max(axis=0) - near.min(axis=0)))
    if extent < 5e-3:
        raise FitError(f"points span {extent * 1e3:.1f} mm: too small to fit")
    if normals is not None:
        n = n_all[sel]
    else:
        n = estimate_normals(p, at=sel)
    p = p[sel]
    n = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    tau = max(2e-3, 0.02 * extent)
    spread = float(np.sqrt(((p - p.mean(axis=0)) ** 2).sum(axis=1).mean()))
    fits = {}
    for k, fn in (
        ("sphere", lambda: _sphere(p, tau, rng)),
        ("cylinder", lambda: _cylinder(p, n, tau, rng)),
        ("box", lambda: _box(p, n, tau, rng)),
    ):
        f = _shape_fit(k, fn, tau, spread)
        if f is not None:
            fits[k] = f
    if enclose and kind is None:
        spanned = _with_spanning_ball(fits, p, n, tau, spread, one_view)
        if spanned is not None:
            return spanned
    return _choose(fits, kind)


def _shape_fit(kind: str, fn, tau: float, spread: float) -> ShapeFit | None:
    """``fn``'s fit (primitive, residuals, uncertainty) reported as a
    ShapeFit (None when the fit failed)."""
    try:
        prim, res, std = fn()
    except (FitError, ValueError, np.linalg.LinAlgError):
        return None
    rms = float(np.sqrt(np.mean(res**2)))
    return ShapeFit(
        kind=kind,
        primitive=prim,
        rms=rms,
        median=float(np.median(np.abs(res))),
        inlier_fraction=float(np.mean(np.abs(res) < tau)),
        score=rms / max(spread, 1e-6),
        graspable=_graspable(kind, prim),
        **std,
    )


def _with_spanning_ball(
    fits: dict, p, n, tau: float, spread: float, one_view: bool
) -> PrimitiveFit | None:
    """The fit with the ball that spans the points for its sphere (see the
    module docstring): chosen where no shape fits graspably; with
    ``one_view``, a fit to try wherever the free sphere is not graspable,
    the chosen shape unchanged. None where it does not apply."""
    sphere = fits.get("sphere")
    none = not any(f.graspable for f in fits.values())
    if not (none or one_view):
        return None
    ball = None if sphere and sphere.graspable else _spanning_ball(p, n, tau, spread)
    if ball is None:
        return None
    with_ball = {**fits, "sphere": ball}
    if none:
        free = ", ".join(_describe(f) for f in fits.values())
        chosen = _choose(with_ball, None)
        why = (
            f"the sphere is the ball that spans the points, the free fits "
            f"being {free}; {chosen.reason}"
        )
    else:
        # One view: the ball is a fit to try, not the chosen shape.
        chosen = _choose(fits, None)
        why = f"{chosen.reason}; the sphere tried is the ball that spans the points"
    return dataclasses.replace(chosen, fits=with_ball, reason=why)


def _spanning_ball(p, n, tau: float, spread: float) -> ShapeFit | None:
    """The ball that spans the points (see the module docstring), None when
    the object is larger than any graspable ball."""
    ball = _shape_fit(
        "sphere", lambda: _enclosing_sphere(p, n, tau, GRASPABLE["sphere"]), tau, spread
    )
    return ball if ball is not None and ball.graspable else None


def _choose(fits: dict, kind: str | None) -> PrimitiveFit:
    """The fit chosen among ``fits`` (see the module docstring)."""
    if not fits:
        raise FitError("no shape could be fitted to the points")
    if kind is not None:
        if kind not in fits or fits[kind].primitive is None:
            raise FitError(f"the {kind} fit failed on these points")
        order = sorted(fits.values(), key=lambda f: f.score)
        runner = next((f.kind for f in order if f.kind != kind), "")
        return PrimitiveFit(kind, fits[kind].primitive, fits, runner, "kind given")
    ok = [f for f in fits.values() if f.graspable]
    if not ok:
        sizes = ", ".join(_describe(f) for f in fits.values())
        raise FitError(f"no graspable primitive fits the points: {sizes}", fits)
    best = min(f.score for f in ok)
    near = [f for f in ok if f.score <= TIE * best]
    chosen = min(near, key=lambda f: SIMPLER_FIRST.index(f.kind))
    rest = sorted((f for f in fits.values() if f is not chosen), key=lambda f: f.score)
    reason = (
        f"{chosen.kind}: score {chosen.score:.3f} (RMS {chosen.rms * 1e3:.1f} mm)"
        + (f", simplest within {TIE:g}x of the best" if chosen.score > best else "")
        + "".join(
            f"; {f.kind} {f.score:.3f}" + ("" if f.graspable else " (not graspable)")
            for f in rest
        )
    )
    return PrimitiveFit(
        chosen.kind, chosen.primitive, fits, rest[0].kind if rest else "", reason
    )


def planning_primitive(primitive):
    """The primitive a fitted ``primitive`` is planned on: itself, or a
    ball smaller than ``SPHERE_PLAN_MIN_RADIUS`` at that radius about the
    same centre."""
    if isinstance(primitive, Sphere) and primitive.radius < SPHERE_PLAN_MIN_RADIUS:
        return dataclasses.replace(primitive, radius=SPHERE_PLAN_MIN_RADIUS)
    return primitive


def _describe(f: ShapeFit) -> str:
    p = f.primitive
    if p is None:
        what = "half-thickness" if f.kind == "box" else "radius"
        return f"{f.kind} {what} {f.size * 100:.1f} cm"
    if f.kind == "box":
        return f"box {np.round(np.array(p.size) * 100, 1).tolist()} cm"
    if f.kind == "cylinder":
        return f"cylinder r {p.radius * 100:.1f} cm, length {p.length * 100:.1f} cm"
    return f"sphere R {p.radius * 100:.1f} cm"
