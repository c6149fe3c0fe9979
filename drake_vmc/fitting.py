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
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_vmc.primitives import Cylinder, FlatBox, Sphere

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
# stays 2 cm below its top, and the little finger meets the table (our E5
# run: a 6.5 cm cup by 4 mm, a 5 cm cube fitted as a cylinder by 19 mm). An
# object that short is about as tall as it is wide; it goes to the sphere
# grasp, from the top, as the published mapping sends near-isotropic
# objects (4 of the 7 such E5 objects then held, against none).
WRAP_MIN_LENGTH = 0.07
# A ball fitted smaller than this (m) is planned on a sphere of this radius,
# the smallest planning sphere of the published experiments: the power
# sphere planned on its own 2 cm ball drops it (the virtual fingers close
# past it), while the 3 cm plan holds balls of R = 2.0-4.5 cm (E1); on E5's
# small balls (R 1.9-2.3 cm) planned at 3 cm, two of three are held, none
# planned at their own size.
SPHERE_PLAN_MIN_RADIUS = 0.03
SIMPLER_FIRST = ("sphere", "cylinder", "box")
TIE = 1.25
MIN_POINTS = 30
FIT_SAMPLE = 1500


class FitError(ValueError):
    """The points are unusable or fit no primitive; the message says why.
    ``fits`` has the shapes' fits when none was graspable (else empty)."""

    def __init__(self, message: str, fits: dict | None = None):
        super().__init__(message)
        self.fits = fits or {}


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


def _make(cls, **kw):
    """The primitive, or None when its size is outside the allowed range."""
    try:
        return cls(**kw)
    except ValueError:
        return None


def _frame_with_z(z: np.ndarray) -> RotationMatrix:
    return RotationMatrix.MakeFromOneVector(z / np.linalg.norm(z), 2)


# A point is off the surface (a stray depth return, a speck) when its
# OUTLIER_NEIGHBOURS nearest neighbours are on average more than
# OUTLIER_FACTOR times as far as they are for the median point: a surface
# sampled at any density keeps all its points (none of E5's meshes, sampled
# at 3,000 points, loses one), while points scattered through the volume
# around it, ten times sparser, go.
OUTLIER_NEIGHBOURS = 8
OUTLIER_FACTOR = 3.0


def surface_points(points: np.ndarray, at: np.ndarray | None = None) -> np.ndarray:
    """Boolean mask of the points (of ``points[at]`` when ``at``, indices,
    is given; their neighbours taken from all) that lie on a surface (a
    statistical outlier filter on the mean distance to the nearest
    neighbours; see OUTLIER_FACTOR)."""
    return _surface_points(points, at)[0]


def _surface_points(points: np.ndarray, at: np.ndarray | None = None):
    """(``surface_points``, the distance beyond which a point is off the
    surface: OUTLIER_FACTOR times the median neighbour distance.)"""
    from scipy.spatial import cKDTree

    query = points if at is None else points[at]
    if len(points) <= OUTLIER_NEIGHBOURS:
        return np.ones(len(query), dtype=bool), np.inf
    d, _ = cKDTree(points).query(query, k=OUTLIER_NEIGHBOURS + 1)
    mean = d[:, 1:].mean(axis=1)
    bound = OUTLIER_FACTOR * float(np.median(mean))
    return mean <= bound, bound


# Normals from noisy points: a point's k nearest neighbours are a patch
# whose thickness (the square root of its least principal variance) is
# noise; when the median patch of NORMAL_PROBES points is thicker than
# NORMAL_FLATNESS times its width (the middle principal axis), k doubles,
# up to NORMAL_MAX_NEIGHBOURS. Sampled surfaces stay at 16 (flatness
# 0.00-0.09); with 1-3 mm of noise the 16 nearest of 2,500 points on a
# 7.5 cm box are a patch as thick as wide (0.45-0.75), and its estimated
# normals tilted the box's thin axis by 12 degrees and moved its centre by
# 8 mm (at 64: within 1 degree and 1 mm; at 32 a centre was 3.2 mm off).
NORMAL_NEIGHBOURS = 16
NORMAL_MAX_NEIGHBOURS = 64
NORMAL_FLATNESS = 0.3
NORMAL_PROBES = 256


def _patch_axes(points, tree, query, k):
    """Eigenvalues and eigenvectors of the k-nearest-neighbour covariance
    of each query point."""
    _, idx = tree.query(query, k=k)
    nb = points[idx]
    nb = nb - nb.mean(axis=1, keepdims=True)
    return np.linalg.eigh(np.matmul(nb.transpose(0, 2, 1), nb))


def estimate_normals(
    points: np.ndarray,
    k: int | None = None,
    at: np.ndarray | None = None,
    max_k: int = NORMAL_MAX_NEIGHBOURS,
) -> np.ndarray:
    """Unit normals from the smallest principal axis of each point's k
    nearest neighbours, turned away from the centroid; of the points
    ``points[at]`` only when ``at`` (indices) is given, their neighbours
    still taken from all the points. ``k`` None: NORMAL_NEIGHBOURS, more
    for noisy points, up to ``max_k`` (see NORMAL_FLATNESS)."""
    from scipy.spatial import cKDTree

    tree = cKDTree(points)
    query = points if at is None else points[at]
    if k is None:
        k = NORMAL_NEIGHBOURS
        probe = query[
            np.linspace(0, len(query) - 1, min(NORMAL_PROBES, len(query))).astype(int)
        ]
        while k < max_k and k < len(points):
            w, _ = _patch_axes(points, tree, probe, k)
            flat = np.sqrt(np.maximum(w[:, 0], 0) / np.maximum(w[:, 1], 1e-30))
            if np.median(flat) <= NORMAL_FLATNESS:
                break
            k *= 2
    _, vecs = _patch_axes(points, tree, query, min(k, len(points)))
    n = vecs[:, :, 0]
    out = query - points.mean(axis=0)
    n *= np.where(np.einsum("ni,ni->n", n, out) < 0, -1.0, 1.0)[:, None]
    return n


# Residual evaluations of the sphere's robust refinement at most: a ball
# converges in a few, while on an elongated object (a pen, a bottle) the
# sphere, which no such object fits, crept on for 150 (0.18 s of a 5000
# point fit).
SPHERE_MAX_NFEV = 40


def _sphere(p: np.ndarray, tau: float, rng) -> tuple:
    from scipy.optimize import least_squares

    A = np.column_stack([2 * p, np.ones(len(p))])
    b = (p * p).sum(axis=1)
    # 200 four-point hypotheses, scored together (the first with the most
    # inliers wins).
    S = np.array([rng.choice(len(p), 4, replace=False) for _ in range(200)])
    A_s, b_s = A[S], b[S]
    ok = np.abs(np.linalg.det(A_s)) > 1e-300
    x = np.zeros((len(S), 4))
    if ok.any():
        x[ok] = np.linalg.solve(A_s[ok], b_s[ok][:, :, None])[:, :, 0]
    c_all = x[:, :3]
    r2 = x[:, 3] + np.einsum("ij,ij->i", c_all, c_all)
    ok &= r2 > 0
    if not ok.any():
        raise FitError("sphere fit: degenerate points")
    c_ok, r_ok = c_all[ok], np.sqrt(r2[ok])
    # |p − c|² expanded, about the points' mean (well conditioned in any
    # frame): a fifth of the time of forming every p − c.
    m = p.mean(axis=0)
    q, cq = p - m, c_ok - m
    d2 = (q * q).sum(axis=1)[None, :] - 2.0 * cq @ q.T + (cq * cq).sum(axis=1)[:, None]
    dist = np.sqrt(np.maximum(d2, 0.0))
    k = int(np.argmax((np.abs(dist - r_ok[:, None]) < tau).sum(axis=1)))
    best = (c_ok[k], r_ok[k])

    # (x, p − c, |p − c|) of the last residual, which the Jacobian reuses.
    last = [None]

    def parts(x):
        if last[0] is None or not np.array_equal(last[0][0], x):
            d = p - x[:3]
            last[0] = (x.copy(), d, np.linalg.norm(d, axis=1))
        return last[0][1:]

    def jac(x):
        # d(|p − c| − r)/d(c, r): the unit vectors from the points to c,
        # and −1.
        d, norm_d = parts(x)
        return np.column_stack(
            [-d / np.maximum(norm_d, 1e-12)[:, None], -np.ones(len(p))]
        )

    sol = least_squares(
        lambda x: parts(x)[1] - x[3],
        np.r_[best[0], best[1]],
        jac=jac,
        loss="soft_l1",
        f_scale=tau,
        max_nfev=SPHERE_MAX_NFEV,
    )
    c, r = sol.x[:3], abs(sol.x[3])
    res = np.linalg.norm(p - c, axis=1) - r
    std = _param_std(sol, res)
    prim = _make(Sphere, radius=float(r), X_WP=RigidTransform(c))
    info = dict(size_std=std[3], centre_std=float(np.linalg.norm(std[:3])))
    return prim, res, dict(info, size=float(r), centre=c)


def _param_std(sol, res) -> np.ndarray:
    J = sol.jac
    dof = max(len(res) - J.shape[1], 1)
    s2 = float(res @ res) / dof
    try:
        cov = np.linalg.inv(J.T @ J) * s2
        return np.sqrt(np.clip(np.diag(cov), 0, None))
    except np.linalg.LinAlgError:
        return np.full(J.shape[1], np.nan)


def _axis_from_normals(n: np.ndarray, rng) -> np.ndarray:
    """The direction most normals are perpendicular to (RANSAC on cross
    products of normal pairs, refined by the least eigenvector of the
    inliers' normal covariance)."""
    sin10 = np.sin(np.radians(10.0))
    # 300 hypotheses from normal pairs at least 17 degrees apart, scored
    # together (the first with the most inliers wins).
    ij = np.array([rng.choice(len(n), 2, replace=False) for _ in range(300)])
    a = np.cross(n[ij[:, 0]], n[ij[:, 1]])
    norm = np.linalg.norm(a, axis=1)
    a = a[norm >= 0.3] / norm[norm >= 0.3, None]
    if len(a) == 0:
        return np.linalg.eigh(n.T @ n)[1][:, 0]
    best = a[int(np.argmax((np.abs(n @ a.T) < sin10).sum(axis=0)))]
    inl = np.abs(n @ best) < sin10
    a = np.linalg.eigh(n[inl].T @ n[inl])[1][:, 0]
    return a if a @ best >= 0 else -a


def _cylinder(p: np.ndarray, n: np.ndarray, tau: float, rng) -> tuple:
    from scipy.optimize import least_squares

    a0 = _axis_from_normals(n, rng)
    side = np.abs(n @ a0) < np.sin(np.radians(25.0))
    q = p[side] if side.sum() >= 10 else p
    R0 = _frame_with_z(a0).matrix()
    o = q.mean(axis=0)

    def unpack(x):
        # Axis tilted by (x[0], x[1]) about R0's x and y; centre offset in
        # the plane across it (x[2], x[3]); radius x[4].
        a = R0 @ np.array([x[1], -x[0], 1.0])
        a /= np.linalg.norm(a)
        c = o + R0[:, 0] * x[2] + R0[:, 1] * x[3]
        return a, c, x[4]

    # (x, t, w, |w|) of the last residual: the solver asks for the
    # Jacobian at the point whose residual it has just taken.
    last = [None]

    def parts(x):
        if last[0] is None or not np.array_equal(last[0][0], x):
            a, c, _ = unpack(x)
            d = q - c
            t = d @ a
            w = d - np.outer(t, a)
            last[0] = (x.copy(), t, w, np.linalg.norm(w, axis=1))
        return last[0][1:]

    def radial(x):
        return parts(x)[2] - x[4]

    def jac(x):
        # With d = q − c, t = d·a and w = d − t a (w ⊥ a, ρ = |w|):
        # dρ/dc = −w/ρ and dρ/da = −t w/ρ, and a = b/|b| with
        # b = R0 (x1, −x0, 1), so that dρ/dx0 = t w·R0y/(ρ|b|) and
        # dρ/dx1 = −t w·R0x/(ρ|b|).
        b = R0 @ np.array([x[1], -x[0], 1.0])
        nb = np.linalg.norm(b)
        t, w, norm_w = parts(x)
        rho = np.maximum(norm_w, 1e-12)
        wx, wy = (w @ R0[:, 0]) / rho, (w @ R0[:, 1]) / rho
        return np.column_stack([t * wy / nb, -t * wx / nb, -wx, -wy, -np.ones(len(q))])

    # Initial centre and radius: an algebraic circle fit across the axis.
    uv = (q - o) @ R0[:, :2]
    A = np.column_stack([2 * uv, np.ones(len(uv))])
    sol0, *_ = np.linalg.lstsq(A, (uv * uv).sum(axis=1), rcond=None)
    r0 = np.sqrt(max(sol0[2] + sol0[:2] @ sol0[:2], 1e-8))
    sol = least_squares(
        radial,
        np.r_[0.0, 0.0, sol0[0], sol0[1], r0],
        jac=jac,
        loss="soft_l1",
        f_scale=tau,
    )
    a, c, r = unpack(sol.x)
    t = (p - c) @ a
    lo, hi = np.percentile(t, [1, 99])
    centre = c + a * 0.5 * (lo + hi)
    length = max(hi - lo, 2 * tau)
    X_WP = RigidTransform(_frame_with_z(a), centre)
    prim = _make(Cylinder, radius=float(abs(r)), length=float(length), X_WP=X_WP)
    res = _cylinder_residual(p, X_WP, abs(r), length)
    std = _param_std(sol, radial(sol.x))
    return (
        prim,
        res,
        dict(
            size=float(abs(r)),
            centre=centre,
            size_std=std[4],
            centre_std=float(np.hypot(std[2], std[3])),
            axis_std=float(np.hypot(std[0], std[1])),
        ),
    )


def _cylinder_residual(p, X_WP, radius: float, length: float) -> np.ndarray:
    q = X_WP.inverse().multiply(p.T).T
    rad = np.hypot(q[:, 0], q[:, 1]) - radius
    ax = np.abs(q[:, 2]) - 0.5 * length
    outside = np.hypot(np.maximum(rad, 0), np.maximum(ax, 0))
    inside = np.minimum(np.maximum(rad, ax), 0)
    return outside + inside


def _dominant_direction(n: np.ndarray, within: float, rng, perp_to=None):
    cos = np.cos(np.radians(within))
    cand = n
    if perp_to is not None:
        cand = n[np.abs(n @ perp_to) < np.sin(np.radians(within))]
        if len(cand) < 3:
            return None
    d = cand[rng.choice(len(cand), min(len(cand), 200), replace=False)]
    if perp_to is not None:
        d = d - np.outer(d @ perp_to, perp_to)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
    # Scored together: the first with the most normals within ``within``,
    # then refined to the principal direction of those normals (a stray
    # point's normal a few degrees off a face's gathers the same face and
    # may win the count: seen 7 degrees off with 10 % outliers).
    best = d[int(np.argmax((np.abs(n @ d.T) > cos).sum(axis=0)))]
    if perp_to is not None:
        return best
    inl = n[np.abs(n @ best) > cos]
    refined = np.linalg.eigh(inl.T @ inl)[1][:, -1]
    return refined if refined @ best >= 0 else -refined


def _box(p: np.ndarray, n: np.ndarray, tau: float, rng) -> tuple:
    d1 = _dominant_direction(n, 10.0, rng)
    d2 = _dominant_direction(n, 10.0, rng, perp_to=d1)
    if d2 is None:
        # No second face: the principal axes of the points across d1.
        q = p - p.mean(axis=0)
        q = q - np.outer(q @ d1, d1)
        d2 = np.linalg.eigh(q.T @ q)[1][:, -1]
    d3 = np.cross(d1, d2)
    R = np.column_stack([d1, d2, d3])
    u = p @ R
    lo, hi = np.percentile(u, [1, 99], axis=0)
    # Each face at the median of its own points (those whose normal is
    # within 10 degrees of the axis): unbiased by noise, unlike the spans.
    # A face counts as seen when it holds a tenth of the points aligned with
    # its axis: on a thin box seen from one side, a few strip points whose
    # estimated normals blend into the large face's are not its hidden twin
    # (taken for one, they halved a 1 cm box in a camera's single view).
    aligned = np.abs(n @ R) > np.cos(np.radians(10.0))
    for k in range(3):
        mid = 0.5 * (lo[k] + hi[k])
        need = max(5, 0.1 * aligned[:, k].sum())
        for side, bound in ((-1, lo), (1, hi)):
            sel = aligned[:, k] & (np.sign(u[:, k] - mid) == side)
            if sel.sum() >= need:
                bound[k] = np.median(u[sel, k])
    size = np.maximum(hi - lo, 2e-3)
    centre = R @ (0.5 * (lo + hi))
    prim = _make(
        FlatBox,
        size=tuple(float(s) for s in size),
        X_WP=RigidTransform(RotationMatrix(R), centre),
    )
    q = u - 0.5 * (lo + hi)
    over = np.abs(q) - 0.5 * size
    res = np.linalg.norm(np.maximum(over, 0), axis=1) + np.minimum(over.max(axis=1), 0)
    # Size std: the spread of the face points about each face.
    k = int(np.argmin(size))
    face = np.abs(np.abs(q[:, k]) - 0.5 * size[k]) < tau
    size_std = float(np.std(np.abs(q[face, k]) - 0.5 * size[k])) if face.any() else tau
    return (
        prim,
        res,
        dict(
            size=float(0.5 * size.min()),
            centre=centre,
            size_std=size_std,
            centre_std=size_std,
        ),
    )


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
) -> PrimitiveFit:
    """Fits sphere, cylinder and box to ``points`` ((N, 3), m, any frame F)
    and chooses one (``kind`` forces it). The primitive's ``X_WP`` is its
    pose in F. Raises FitError on too few or non-finite points, or when no
    shape is graspable (with each fit's size)."""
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
        try:
            prim, res, std = fn()
        except (FitError, ValueError, np.linalg.LinAlgError):
            continue
        rms = float(np.sqrt(np.mean(res**2)))
        fits[k] = ShapeFit(
            kind=k,
            primitive=prim,
            rms=rms,
            median=float(np.median(np.abs(res))),
            inlier_fraction=float(np.mean(np.abs(res) < tau)),
            score=rms / max(spread, 1e-6),
            graspable=_graspable(k, prim),
            **std,
        )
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


def sample_surface(mesh, n: int = 3000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` points and their normals sampled uniformly on a trimesh mesh."""
    import trimesh

    pts, face = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return np.asarray(pts), np.asarray(mesh.face_normals[face])
