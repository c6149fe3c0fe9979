"""fit_primitive on sampled surfaces: kind, size and pose recovered in any
pose with 1 mm noise; the report; bad input; everyday meshes when present."""

from pathlib import Path

import numpy as np
import pytest
import trimesh

from drake_vmc.fitting import FitError, fit_primitive

RNG = np.random.default_rng(7)
SHARED = Path(__file__).resolve().parents[2] / "shared" / "objects" / "meshes"


def _sampled(mesh, n=2500, noise=0.001):
    T = trimesh.transformations.random_rotation_matrix(RNG.random(3))
    T[:3, 3] = RNG.uniform(-0.5, 0.5, 3)
    mesh = mesh.copy()
    mesh.apply_transform(T)
    p, face = trimesh.sample.sample_surface(mesh, n, seed=3)
    return p + RNG.normal(0, noise, p.shape), T


CASES = [("sphere", r) for r in (0.03, 0.0375, 0.045)]
CASES += [("cylinder", r) for r in (0.015, 0.025, 0.035)]
CASES += [("box", t) for t in (0.005, 0.0125, 0.02)]


def _mesh(kind, size):
    if kind == "sphere":
        return trimesh.creation.icosphere(4, radius=size)
    if kind == "cylinder":
        return trimesh.creation.cylinder(radius=size, height=0.12, sections=64)
    return trimesh.creation.box([2 * size, 0.075, 0.075])


@pytest.mark.parametrize("kind, size", CASES)
def test_kind_size_and_pose_are_recovered(kind, size):
    points, T = _sampled(_mesh(kind, size))
    fit = fit_primitive(points)
    prim = fit.primitive
    got = prim.half_thickness if kind == "box" else prim.radius
    centre = np.linalg.norm(prim.X_WP.translation() - T[:3, 3])
    print(
        f"\n{kind} {size * 100} cm: {fit.reason}; size error "
        f"{(got - size) * 1e3:+.2f} mm, centre {centre * 1e3:.2f} mm"
    )
    assert fit.kind == kind
    assert abs(got - size) <= 0.002 and centre <= 0.002
    if kind == "cylinder":
        axis = prim.X_WP.rotation().col(2)
        assert np.degrees(np.arccos(min(1.0, abs(axis @ T[:3, 2])))) <= 5.0
    if kind == "box":
        thin = prim.X_WP.rotation().col(prim.thin_axis)
        assert np.degrees(np.arccos(min(1.0, abs(thin @ T[:3, 0])))) <= 5.0
    # The report: all three shapes, a runner-up, an uncertainty.
    assert set(fit.fits) == {"sphere", "cylinder", "box"}
    assert fit.runner_up in fit.fits and fit.runner_up != kind
    assert 0 < fit.chosen.size_std < 0.002
    assert fit.to_dict()["kind"] == kind


def test_kind_forces_the_shape():
    points, _ = _sampled(_mesh("sphere", 0.03))
    fit = fit_primitive(points, kind="cylinder")
    assert fit.kind == "cylinder" and fit.fits["cylinder"].rms > fit.fits["sphere"].rms


@pytest.mark.parametrize(
    "points, match",
    [
        (np.zeros((10, 3)), "at least"),
        (np.full((100, 3), np.nan), "0 finite points"),
        (np.zeros((100, 2)), r"\(N, 3\)"),
        (np.zeros((100, 3)), "too small"),
    ],
)
def test_bad_points_raise_a_fit_error(points, match):
    with pytest.raises(FitError, match=match):
        fit_primitive(points)


def test_an_object_too_large_for_the_hand_is_refused():
    points, _ = _sampled(trimesh.creation.icosphere(4, radius=0.15))
    with pytest.raises(FitError, match="no graspable primitive"):
        fit_primitive(points)


EVERYDAY = {
    "pb_ball_6cm": "sphere",
    "gr_adroit_ball": "sphere",
    "rs_can": "cylinder",
    "rs_bottle": "cylinder",
    # 6.5 cm tall, 5.4 cm wide: too short for the wrap (WRAP_MIN_LENGTH).
    "mw_cup": "sphere",
    "dish_plate_8in": "box",
    "gs_chopping_board": "box",
    "rs_cereal": "box",
}


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/objects absent")
@pytest.mark.parametrize("name, kind", sorted(EVERYDAY.items()))
def test_everyday_meshes_get_the_primitive_of_their_shape(name, kind):
    mesh = trimesh.load(SHARED / f"{name}.obj", force="mesh")
    points, _ = _sampled(mesh, noise=0.0)
    fit = fit_primitive(points)
    print(f"\n{name}: {fit.reason}")
    assert fit.kind == kind
