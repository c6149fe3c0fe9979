"""Surface points and their normals from raw points: the statistical
outlier filter that drops stray returns, and normals from each point's
nearest neighbours."""

from __future__ import annotations

import numpy as np

# A point is off the surface (a stray depth return, a speck) when its
# OUTLIER_NEIGHBOURS nearest neighbours are on average more than
# OUTLIER_FACTOR times as far as they are for the median point: a surface
# sampled at any density keeps all its points, while points scattered
# through the volume around it, ten times sparser, go.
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
# up to NORMAL_MAX_NEIGHBOURS: a sampled surface stays at 16, a camera's
# noisy cloud gets a patch wide enough to be flat.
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
