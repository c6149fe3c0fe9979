"""The robust fits of one shape each to surface points: a sphere (RANSAC,
then a soft-L1 refinement), a cylinder (the axis the normals are most
perpendicular to, then a soft-L1 refinement) and a box (the dominant normal
directions, the faces at their points' medians). Each returns the
primitive, its residuals and the uncertainty of its parameters.

Frames (the package key): F the points' frame, P the fitted primitive.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere


class FitError(ValueError):
    """The points are unusable or fit no primitive; the message says why.
    ``fits`` has the shapes' fits when none was graspable (else empty)."""

    def __init__(self, message: str, fits: dict | None = None):
        super().__init__(message)
        self.fits = fits or {}


def _make(cls, **kw):
    """The primitive, or None when its size is outside the allowed range."""
    try:
        return cls(**kw)
    except ValueError:
        return None


def _frame_with_z(z: np.ndarray) -> RotationMatrix:
    return RotationMatrix.MakeFromOneVector(z / np.linalg.norm(z), 2)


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
    return _sphere_solution(sol, p, abs(sol.x[3]))


def _sphere_solution(sol, p: np.ndarray, r: float) -> tuple:
    """(the sphere of ``sol``'s centre and radius ``r``, its residuals on
    ``p``, its size, centre and their uncertainty)."""
    c, r = sol.x[:3], float(r)
    res = np.linalg.norm(p - c, axis=1) - r
    std = _param_std(sol, res)
    prim = _make(Sphere, radius=r, X_WP=RigidTransform(c))
    info = dict(size_std=std[3], centre_std=float(np.linalg.norm(std[:3])))
    return prim, res, dict(info, size=r, centre=c)


def _enclosing_sphere(p: np.ndarray, n: np.ndarray, tau: float, radii) -> tuple:
    """The sphere fit with its radius bounded to ``radii`` (lo, hi) and to
    half the points' largest extent (the 1-99 % span along their principal
    axes): the ball that spans the object. Its centre starts that radius
    behind the points' mean normal, so that a one-sided view (a flat face)
    puts it behind the face rather than on it. Raises FitError when the
    object is larger than the largest ball or smaller than the smallest."""
    from scipy.optimize import least_squares

    m = p.mean(axis=0)
    _, _, Vt = np.linalg.svd(p - m, full_matrices=False)
    q = (p - m) @ Vt.T
    span = float((np.percentile(q, 99, axis=0) - np.percentile(q, 1, axis=0)).max())
    lo, hi = radii
    if not 2 * lo <= span <= 2 * hi:
        raise FitError(
            f"enclosing sphere: the points span {span * 100:.1f} cm, outside "
            f"[{2 * lo * 100:.1f}, {2 * hi * 100:.1f}] cm"
        )
    r_max = 0.5 * span
    c0 = m - r_max * n.mean(axis=0)
    sol = least_squares(
        lambda x: np.linalg.norm(p - x[:3], axis=1) - x[3],
        np.r_[c0, r_max],
        bounds=(np.r_[np.full(3, -np.inf), lo], np.r_[np.full(3, np.inf), r_max]),
        loss="soft_l1",
        f_scale=tau,
        max_nfev=SPHERE_MAX_NFEV,
    )
    return _sphere_solution(sol, p, sol.x[3])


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
