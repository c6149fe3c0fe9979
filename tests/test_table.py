"""Objects found on a plain table: the resting poses they are found in, and
a grasp from the table of each kind of object (a ball, a standing can, a
bar lying on its side; a box lies in ``test_tip_pinch``), planned with
the table as the fingers' support plane and validated on the table."""

import numpy as np
import pytest
import trimesh

from drake_vmc.objects import candidates
from drake_vmc.objects.candidates import mesh_candidates
from drake_vmc.objects.choice import present_object
from drake_vmc.objects.mesh_grasp import grasp_mesh
from drake_vmc.objects.meshes import resting_poses, sampled_rest


def _export(mesh, tmp_path, name):
    path = tmp_path / f"{name}.obj"
    mesh.export(path)
    return str(path)


def _has_up(poses, up, tol_deg=2.0):
    return any(
        np.degrees(np.arccos(np.clip(u @ up, -1, 1))) < tol_deg for u, _ in poses
    )


def test_resting_poses_of_a_box_cylinder_and_cone(tmp_path):
    """A box rests on each of its six faces, its largest most often; a
    cylinder on its ends and its side; a cone on its base and on its side,
    its axis tilted by the half angle from the table."""
    box = resting_poses(
        _export(trimesh.creation.box([0.04, 0.08, 0.12]), tmp_path, "b")
    )
    for axis in np.eye(3):
        assert _has_up(box, axis) and _has_up(box, -axis)
    assert abs(box[0][0][0]) > 0.999  # the 8 x 12 cm faces first
    assert sum(p for _, p in box) == pytest.approx(1.0, abs=1e-6)
    cyl = resting_poses(
        _export(trimesh.creation.cylinder(0.02, 0.1, sections=32), tmp_path, "c")
    )
    assert _has_up(cyl, [0, 0, 1]) and _has_up(cyl, [0, 0, -1])
    assert any(abs(u[2]) < 1e-3 for u, _ in cyl)  # on its side
    r, h = 0.03, 0.06
    cone = resting_poses(
        _export(trimesh.creation.cone(r, h, sections=48), tmp_path, "k")
    )
    assert _has_up(cone, [0, 0, 1])  # on its base (apex up)
    # On its side the up leans from the axis by 90° − half angle... its
    # component along the axis is −sin(half angle) (the apex down).
    half = np.arctan2(r, h)
    side = [u for u, _ in cone if abs(u[2] + np.sin(half)) < 0.02]
    assert side, [u for u, _ in cone]


def test_sampled_rest_follows_the_probabilities(tmp_path):
    path = _export(trimesh.creation.box([0.02, 0.08, 0.12]), tmp_path, "slab")
    poses = resting_poses(path)
    draws = [sampled_rest(path, s)[0] for s in range(300)]
    # The two large faces take most of the draws, as their probability.
    big = sum(p for u, p in poses if abs(u[0]) > 0.999)
    frac = np.mean([abs(poses[k][0][0]) > 0.999 for k in draws])
    assert frac == pytest.approx(big, abs=0.08)
    assert sampled_rest(path, 5) == sampled_rest(path, 5)


def test_table_candidates_are_the_tables(tmp_path):
    """On the table only the table's presentations apply, all on the plain
    table, each planned with the table as its plane and in the one rest
    the object was found in; the stands' candidates have no plane."""
    path = _export(trimesh.creation.icosphere(3, 0.03), tmp_path, "ball")
    k, _, _ = sampled_rest(path, 0)
    table = mesh_candidates(path, disposition="table", seed=0)
    assert table and {c.source for c in table} <= {
        "ball from the table",
        "lying wrap from the table",
        "tip pinch from the table",
        "standing wrap",
    }
    for c in table:
        assert c.presentation.support.kind == "table"
        assert c.rest == k
    assert all(
        c.presentation.support_plane is not None
        for c in table
        if c.source != "standing wrap"
    )
    stands = mesh_candidates(path)
    assert all(c.presentation.support_plane is None for c in stands)
    assert not {c.source for c in stands} & {"ball from the table"}
    with pytest.raises(ValueError, match="disposition"):
        mesh_candidates(path, disposition="shelf")
    with pytest.raises(ValueError, match="kind and rules"):
        present_object(path, kind="sphere", disposition="table")


@pytest.mark.parametrize(
    "name, mesh, mass, source",
    [
        ("ball", trimesh.creation.icosphere(3, 0.03), 0.05, "ball from the table"),
        (
            "can",
            trimesh.creation.cylinder(radius=0.033, height=0.12, sections=48),
            0.13,
            "standing wrap",
        ),
    ],
)
def test_grasp_from_the_table(tmp_path, monkeypatch, name, mesh, mass, source):
    """A 6 cm ball and a standing can, found on the table (seed 0), are
    held: the ball by the power sphere whose fingers stop on the table,
    the can by the wrap from the side. (The tip pinch, which the table's
    weights would choose for both, and which holds both, is left out.)"""
    monkeypatch.setattr(
        candidates,
        "_REGISTRY",
        [e for e in candidates._REGISTRY if e.name != "tip pinch from the table"],
    )
    path = _export(mesh, tmp_path, name)
    got = grasp_mesh(path, mass=mass, strategy="scored", disposition="table", seed=0)
    chosen = got.presentation.choice["chosen"]
    assert chosen["presentation"] == source
    assert got.presentation.choice["rest"]["probability"] > 0
    assert got.outcome.success, got.outcome.reason


def test_lying_bar_is_lifted_off_the_table(tmp_path, monkeypatch):
    """A 4.4 cm bar lying on the table (a 12-sided prism, 80 g) is wrapped
    from the top, its fingers stopping on the table beside it, and lifted
    off it in the hand; it settles some millimetres into the fingers as
    it leaves the table (the trial's 1 cm slip bound is the next step).
    (The tip pinch, which would take it first, is left out.)"""
    monkeypatch.setattr(
        candidates,
        "_REGISTRY",
        [e for e in candidates._REGISTRY if e.name != "tip pinch from the table"],
    )
    path = _export(
        trimesh.creation.cylinder(radius=0.022, height=0.14, sections=12),
        tmp_path,
        "bar",
    )
    got = grasp_mesh(path, mass=0.08, strategy="scored", disposition="table", seed=0)
    assert (
        got.presentation.choice["chosen"]["presentation"] == "lying wrap from the table"
    )
    o = got.outcome
    assert o.lift > 0.07 and sum(o.contacts.values()) >= 3, o.to_dict()
    assert o.slip < 0.02
