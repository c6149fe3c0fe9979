"""Object meshes as the object pipeline reads them: the mesh (read once per
process), its surface samples, its stable resting poses and its centre of
mass.

Frames (the package key): M the mesh's own frame (its file's).
"""

from __future__ import annotations

import functools
import zlib
from pathlib import Path

import numpy as np

from drake_vmc.objects.fitting import PrimitiveFit, fit_primitive
from drake_vmc.station.real_objects import check_mesh, read_trimesh

# Surface samples for a mesh's fit (uniform by area, seeded).
FIT_SAMPLES = 3000


@functools.lru_cache(maxsize=64)
def load_mesh(path: str):
    """The mesh at ``path`` (trimesh, ``real_objects.read_trimesh``), read
    once per process; not to be modified. Raises ObjectError when it is no
    object (``real_objects.check_mesh``)."""
    check_mesh(str(path))
    return read_trimesh(str(path))


def sample_surface(mesh, n: int = 3000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` points and their normals sampled uniformly on a trimesh mesh."""
    import trimesh

    pts, face = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return np.asarray(pts), np.asarray(mesh.face_normals[face])


@functools.lru_cache(maxsize=64)
def surface_samples(path: str, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``sample_surface`` of the mesh at ``path``, sampled once per process
    for each (``n``, ``seed``): the choice's terms and the presentations that
    refit a shape read the same points. Not to be modified."""
    points, normals = sample_surface(load_mesh(str(path)), n, seed=seed)
    points.setflags(write=False)
    normals.setflags(write=False)
    return points, normals


@functools.lru_cache(maxsize=256)
def resting_poses(path: str) -> tuple[tuple[np.ndarray, float], ...]:
    """(the world's up direction in the mesh's frame M, its probability) of
    each stable pose of the mesh on a plane, most probable first (trimesh's
    quasi-static ``compute_stable_poses``, uniform density: the chance
    that the mesh, dropped in a random orientation, comes to rest so)."""
    import trimesh

    transforms, probs = trimesh.poses.compute_stable_poses(load_mesh(path))
    return tuple(
        (np.asarray(T[2, :3], dtype=float), float(p))
        for T, p in zip(transforms, probs, strict=True)
    )


def resting_ups(path: str) -> tuple[np.ndarray, ...]:
    """The world's up direction in M in each stable pose, most probable
    first (``resting_poses``)."""
    return tuple(up for up, _ in resting_poses(path))


def sampled_rest(path: str, seed: int) -> tuple[int, np.ndarray, float]:
    """(index, up in M, probability) of the resting pose in which the mesh
    is found on a table, drawn by ``seed`` with the poses' probabilities
    (``resting_poses``): as it would come to rest where it was put down.
    The draw is seeded by ``seed`` and the file's name together, so that
    the meshes of a set are drawn independently."""
    poses = resting_poses(path)
    p = np.array([q for _, q in poses], dtype=float)
    p = p / p.sum() if p.sum() > 0 else np.full(len(p), 1.0 / len(p))
    rng = np.random.default_rng([int(seed), zlib.crc32(Path(path).stem.encode())])
    k = int(rng.choice(len(poses), p=p))
    return k, poses[k][0], float(poses[k][1])


def resting_up(path: str) -> np.ndarray:
    """The world's up direction in M in the mesh's most probable stable
    pose (``resting_ups``)."""
    return resting_ups(path)[0]


@functools.lru_cache(maxsize=256)
def mesh_com(path: str) -> np.ndarray:
    """The mesh's centre of mass in its frame M (uniform density, as the
    trial's inertia)."""
    return np.asarray(load_mesh(path).center_mass, dtype=float)


def fit_mesh(path: str, *, kind: str | None = None, seed: int = 0) -> PrimitiveFit:
    """``fit_primitive`` of FIT_SAMPLES points sampled on the mesh at ``path``
    (in its own frame M)."""
    points, normals = sample_surface(load_mesh(str(path)), FIT_SAMPLES, seed=seed)
    return fit_primitive(points, normals=normals, kind=kind, seed=seed)
