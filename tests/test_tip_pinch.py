"""The tip pinch: its plan on a box on the table, its presentation of a
box found lying, and a box taken off the table by it."""

import numpy as np
import pytest
import trimesh
from pydrake.math import RotationMatrix

from drake_vmc.common.grasps import PUBLISHED_GRASPS, GraspParams, GraspType
from drake_vmc.common.primitives import FlatBox
from drake_vmc.common.robots import coupled_reference
from drake_vmc.common.support_plane import SupportPlane
from drake_vmc.experiments.specs import ExperimentSpec
from drake_vmc.objects import candidates
from drake_vmc.objects.mesh_grasp import grasp_mesh
from drake_vmc.objects.tip_pinch import (
    PAD_BAND,
    TIP_PINCH_MIN_HEIGHT,
    footprint_box,
    pinch_site,
    present_tip_pinch,
    takes_tip_pinch,
)
from drake_vmc.vmc.hand_points import HAND_POINTS, POINT_INDEX
from drake_vmc.vmc.placement import (
    TIP_PINCH_DEPTH,
    TIP_PINCH_MARGIN,
    _hand_point_kinematics,
    _hand_points_at,
    default_params,
    default_X_PH,
    opened_for_width,
    preshape_vector,
    tip_pinch_gap,
    widest_tip_pinch,
)
from drake_vmc.vmc.planning import plan_grasp
from drake_vmc.vmc.virtual_object import rest_lengths


def _points_in_P(plan) -> np.ndarray:
    kin = _hand_point_kinematics()
    q = plan.q_final
    p_HQ = kin.CalcFromState(q, np.zeros_like(q)).p
    return plan.X_PH.multiply(p_HQ.T).T


@pytest.mark.parametrize("size", [(0.03, 0.05, 0.15), (0.05, 0.05, 0.05)])
def test_tip_pinch_plan_presses_the_sides_above_the_table(size):
    """On a box resting on the table (P's x up, y the pinched width), the
    plan ends with the index and middle pads on one side face and the
    thumb's on the other, squeezed in by about the squeeze depth, the
    thumb opposite the fingers along the length, and every hand point's
    pad above the table."""
    box = FlatBox(size=size)
    h, w = 0.5 * size[0], 0.5 * size[1]
    plane = SupportPlane((1.0, 0.0, 0.0), -h)
    params = GraspParams.default(GraspType.TIP_PINCH)
    plan = plan_grasp(box, GraspType.TIP_PINCH, support_plane=plane)
    p = _points_in_P(plan)
    rho = np.array([q.rho for q in HAND_POINTS])
    assert (plane.heights(p) - rho).min() > 0.001
    ff, mf, th = (p[POINT_INDEX[n]] for n in ("ff_distal", "mf_distal", "th_distal"))
    pad = HAND_POINTS[POINT_INDEX["ff_distal"]].rho
    for f in (ff, mf):
        # The pad's centre rests rho − squeeze outside the face, give or
        # take the few millimetres the closure leaves (fingers on +y).
        assert f[1] == pytest.approx(w + pad - params.squeeze_depth, abs=0.006)
    rho_th = HAND_POINTS[POINT_INDEX["th_distal"]].rho
    assert th[1] < -(w + rho_th - params.squeeze_depth) + 0.006
    # The terminals slide on the two faces across the pinched width, at
    # their points' rest depth: w + rho − squeeze from the mid-plane.
    names = ("ff_distal", "mf_distal", "th_distal")
    # (The squeeze no deeper than the virtual object's: its rest lengths,
    # counted from the box's core, keep the pads' floor.)
    t = box.half_thickness
    R = (
        rest_lengths(
            box, tuple(HAND_POINTS[POINT_INDEX[n]] for n in names), params.squeeze_depth
        )
        - t
        + w
    )
    np.testing.assert_allclose(
        plan.terminal_positions.reshape(-1, 3)[:, 1], R * [1, 1, -1], atol=1e-9
    )
    assert abs(th[2] - 0.5 * (ff[2] + mf[2])) < 0.01
    # The pads are on the sides, below the top.
    assert max(ff[0], mf[0], th[0]) < h


@pytest.mark.parametrize("size", [(0.05, 0.05, 0.05), (0.024, 0.09, 0.1)])
def test_the_real_coupled_hand_reaches_the_tip_pinch_plan(size):
    """The real hand drives each finger's J1 and J2 together
    (``coupled_reference``); the tip pinch's plan ends where it can go:
    its pads within half a millimetre of the plan's. Planned with
    independent distal joints, as the published grasps are, the coupled
    hand puts them 4 mm or more away (the pads lift and stop short)."""
    box = FlatBox(size=size)
    plane = SupportPlane((1.0, 0.0, 0.0), -0.5 * size[0])
    kin = _hand_point_kinematics()
    names = ("ff_distal", "mf_distal", "ff_tip", "mf_tip")
    off = {}
    for k in (0.0, None):
        params = default_params(box, GraspType.TIP_PINCH)
        if k is not None:
            params = params.replace(distal_coupling_stiffness=k)
        plan = plan_grasp(box, GraspType.TIP_PINCH, params, support_plane=plane)
        q = plan.q_final
        p = kin.CalcFromState(q, np.zeros_like(q)).p
        p_real = kin.CalcFromState(coupled_reference(q), np.zeros_like(q)).p
        off[k] = max(
            np.linalg.norm(p[POINT_INDEX[n]] - p_real[POINT_INDEX[n]]) for n in names
        )
    assert off[None] < 5e-4
    assert off[0.0] > 4e-3


def _corners(size, R: RotationMatrix, p) -> np.ndarray:
    h = 0.5 * np.asarray(size)
    c = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
    return (R.matrix() @ c.T).T + p


def test_present_tip_pinch_bounds_the_footprint():
    """The box round a block's points in its rest: height along the
    rest's up (P's x), the footprint's narrow side P's y (the pinched
    width), its centre the block's; too wide or too low an object is not
    presented."""
    R = RotationMatrix.MakeZRotation(0.3)
    p = np.array([0.01, 0.02, 0.03])
    ((name, shown),) = present_tip_pinch(
        _corners((0.15, 0.05, 0.03), R, p), [0, 0, -1.0]
    )
    assert name == "footprint"
    assert shown.primitive.size == pytest.approx((0.03, 0.05, 0.15))
    X_MP = shown.X_PO.inverse()
    assert X_MP.rotation().col(0) @ [0, 0, -1.0] == pytest.approx(1.0)
    assert abs(X_MP.rotation().col(1) @ R.col(1)) == pytest.approx(1.0)
    assert X_MP.translation() == pytest.approx(p)
    wide = widest_tip_pinch() + 0.005
    assert not present_tip_pinch(_corners((0.15, wide, 0.03), R, p), [0, 0, 1.0])
    low = TIP_PINCH_MIN_HEIGHT - 0.003
    assert not present_tip_pinch(_corners((0.15, 0.05, low), R, p), [0, 0, 1.0])


def _pads_height(dims) -> float:
    """Where placement's rule puts the pads' centres on a box (P's x, from
    its centre): TIP_PINCH_DEPTH below its top, or at mid-height."""
    return 0.5 * dims[0] - min(TIP_PINCH_DEPTH, 0.5 * dims[0])


def test_pinch_site_of_a_straight_sided_box_is_the_box():
    """On a block's surface the pads meet its two side faces wherever they
    stop: the pinch site is the footprint's box itself, pads at
    placement's height."""
    mesh = trimesh.creation.box([0.12, 0.05, 0.06])
    S, _ = trimesh.sample.sample_surface(mesh, 3000, seed=0)
    X, dims = footprint_box(mesh.vertices, [0, 0, 1.0])
    X2, dims2 = pinch_site(S, X, dims)
    assert dims2 == pytest.approx(dims, abs=0.002)
    assert X2.translation() == pytest.approx(X.translation(), abs=0.002)


def test_pinch_site_puts_the_pads_under_a_round_side():
    """On a can lying on the table the pads stop a pad band under its axis
    (the widest section: above it the side slopes in, and the squeeze
    would push the can down out of them), the box as wide as the can is
    within a pad's reach of them (its diameter), and its top where
    placement's rule then puts the pads."""
    r = 0.025
    mesh = trimesh.creation.cylinder(radius=r, height=0.08, sections=48)
    mesh.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    mesh.apply_translation([0, 0, r])
    S, _ = trimesh.sample.sample_surface(mesh, 3000, seed=0)
    X, dims = footprint_box(mesh.vertices, [0, 0, 1.0])
    X2, dims2 = pinch_site(S, X, dims)
    pads_z = X2.translation()[2] + _pads_height(dims2)
    assert pads_z == pytest.approx(r - PAD_BAND, abs=0.004)
    assert dims2[1] == pytest.approx(2 * r, abs=0.002)
    assert X2.translation()[2] - 0.5 * dims2[0] == pytest.approx(0.0, abs=1e-3)


def test_pinch_site_needs_something_under_the_pads():
    """Two blocks 10 cm apart along the footprint's length (a dumbbell
    without its bar): the pads, at the footprint's centre, would close on
    nothing, and no pinch is presented there."""
    a = trimesh.creation.box([0.04, 0.04, 0.04])
    a.apply_translation([0.07, 0, 0.02])
    b = a.copy()
    b.apply_translation([-0.14, 0, 0])
    mesh = trimesh.util.concatenate([a, b])
    S, _ = trimesh.sample.sample_surface(mesh, 3000, seed=0)
    X, dims = footprint_box(mesh.vertices, [0, 0, 1.0])
    assert pinch_site(S, X, dims) is None


def test_pinch_site_passes_a_rod_too_thin_to_get_under():
    """A 1.6 cm rod lying on the table is widest 8 mm up, below where the
    pads' centres stop (PAD_LOWEST): their contacts would sit above its
    axis and squeeze it out, and no pinch is presented; a 1.6 cm square
    bar (straight sides) is."""
    rod = trimesh.creation.cylinder(radius=0.008, height=0.15, sections=32)
    rod.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    rod.apply_translation([0, 0, 0.008])
    bar = trimesh.creation.box([0.15, 0.016, 0.016])
    bar.apply_translation([0, 0, 0.008])
    for mesh, held in ((rod, False), (bar, True)):
        S, _ = trimesh.sample.sample_surface(mesh, 3000, seed=0)
        X, dims = footprint_box(mesh.vertices, [0, 0, 1.0])
        assert (pinch_site(S, X, dims) is not None) == held


def test_a_long_piece_is_also_pinched_through_its_centre_of_mass():
    """A 20 cm handle with a 4 cm block at one end, lying on the table:
    besides its footprint's centre, it is pinched through its centre of
    mass (where its weight makes no couple about the pinch), the box
    there as long as the piece reaches both ways."""
    handle = trimesh.creation.box([0.2, 0.02, 0.02])
    handle.apply_translation([0, 0, 0.01])
    head = trimesh.creation.box([0.04, 0.04, 0.04])
    head.apply_translation([0.1, 0, 0.02])
    mesh = trimesh.util.concatenate([handle, head])
    S, _ = trimesh.sample.sample_surface(mesh, 3000, seed=0)
    com = mesh.center_mass
    shown = dict(present_tip_pinch(mesh.vertices, [0, 0, 1.0], None, S, com))
    assert set(shown) == {"footprint", "footprint at its centre of mass"}
    X = shown["footprint at its centre of mass"].X_PO.inverse()
    box = shown["footprint at its centre of mass"].primitive.size
    assert X.translation()[0] == pytest.approx(com[0], abs=0.002)
    reach = min(com[0] - mesh.bounds[0, 0], mesh.bounds[1, 0] - com[0])
    assert box[2] == pytest.approx(2 * reach, abs=0.004)
    assert shown["footprint"].X_PO.inverse().translation()[0] == pytest.approx(
        mesh.bounds.mean(axis=0)[0], abs=0.002
    )


def test_a_lying_can_is_pinched_under_its_widest(tmp_path, monkeypatch):
    """A 5 cm can (130 g) lying on the table (the rest seed 1 draws),
    taken by the tip pinch alone (the other candidates left out), is
    lifted and held: the pads meet it under its axis. (Pinched at its
    axis, the pads' contacts sit above it and the can slides down out of
    them as it is lifted: dropped.)"""
    monkeypatch.setattr(
        candidates,
        "_REGISTRY",
        [e for e in candidates._REGISTRY if e.name == "tip pinch from the table"],
    )
    path = tmp_path / "can.obj"
    trimesh.creation.cylinder(radius=0.025, height=0.08, sections=32).export(path)
    got = grasp_mesh(
        str(path), mass=0.13, strategy="scored", disposition="table", seed=1
    )
    chosen = got.presentation.choice["chosen"]
    assert chosen["grasp_type"] == "tip_pinch"
    box = chosen["primitive"]["size"]
    # Lying (its length along the box's), the pads below its axis.
    assert box[2] == pytest.approx(0.08, abs=0.002)
    assert _pads_height(box) + 0.5 * box[0] < 0.025 - 0.5 * PAD_BAND
    assert got.outcome.success, got.outcome.to_dict()


def test_tip_pinch_opens_for_the_width():
    """The preshape opens as wide as the box needs and no wider: the open
    pads clear it by the margin on each side, up to the widest aperture."""
    base = GraspParams.default(GraspType.TIP_PINCH)
    assert opened_for_width(base, 0.03) == base
    for w in (0.07, 0.09, 0.11):
        gap = tip_pinch_gap(opened_for_width(base, w))
        assert gap == pytest.approx(w + 2 * TIP_PINCH_MARGIN, abs=5e-4)
    assert widest_tip_pinch() > 0.1


@pytest.mark.parametrize("width", [0.03, 0.07, 0.09])
def test_the_thumb_starts_opposite_the_fingers_across_the_box(width):
    """The hand is turned about the vertical so that its preshaped thumb
    tip and the index and middle tips' mean lie on one line across the
    box (P's y) at every aperture, level along its length (P's z): the
    thumb closes across the box instead of sweeping along its side. The
    turn is the hand's kinematics (28-30 degrees), and P's x stays up."""
    box = FlatBox(size=(0.03, width, 0.1))
    params = default_params(box, GraspType.TIP_PINCH)
    X_PH = default_X_PH(box, GraspType.TIP_PINCH, params)
    tips = _hand_points_at(
        preshape_vector(params), ["rh_fftip", "rh_mftip", "rh_thtip"]
    )
    fingers = X_PH.multiply(0.5 * (tips["rh_fftip"] + tips["rh_mftip"]))
    thumb = X_PH.multiply(tips["rh_thtip"])
    assert thumb[2] == pytest.approx(fingers[2], abs=1e-6)
    assert thumb[1] < -0.5 * width < 0.5 * width < fingers[1]
    assert abs(thumb[1] + fingers[1]) < 1e-6
    R_PH = X_PH.rotation().matrix()
    assert R_PH[:, 1] == pytest.approx([1.0, 0.0, 0.0], abs=1e-9)
    turn = np.degrees(np.arccos(R_PH[1, 2]))
    assert 25.0 < turn < 32.0


@pytest.mark.parametrize("size", [(0.03, 0.05, 0.15), (0.024, 0.09, 0.1)])
def test_the_thumb_is_tied_opposite_where_the_fingers_touched(size):
    """The fingers' pads meet their face at an angle (the hand is turned,
    ``placement._tip_pinch_X_PH``) and, squeezed in, slide on along it;
    the thumb's terminal ends opposite where they first touched it (their
    pad centres a pad radius from the face, from the recorded closure),
    not where their terminals end, which is over a centimetre further."""
    box = FlatBox(size=size)
    w = 0.5 * size[1]
    plane = SupportPlane((1.0, 0.0, 0.0), -0.5 * size[0])
    plan = plan_grasp(box, GraspType.TIP_PINCH, support_plane=plane)
    kin = _hand_point_kinematics()
    traj = plan.q_trajectory
    times = np.arange(traj.start_time(), plan.closure_duration, 0.002)
    touched = {}
    for t in times:
        q = traj.value(t).ravel()
        p = plan.X_PH.multiply(kin.CalcFromState(q, np.zeros_like(q)).p.T).T
        for n in ("ff_distal", "mf_distal"):
            rho = HAND_POINTS[POINT_INDEX[n]].rho
            if n not in touched and p[POINT_INDEX[n]][1] <= w + rho:
                touched[n] = p[POINT_INDEX[n]][2]
    assert set(touched) == {"ff_distal", "mf_distal"}
    at = 0.5 * (touched["ff_distal"] + touched["mf_distal"])
    ends_P = plan.terminal_positions.reshape(-1, 3)
    T = dict(zip(plan.terminal_points, ends_P, strict=True))
    assert T["th_distal"][2] == pytest.approx(at, abs=0.003)
    ends = 0.5 * (T["ff_distal"][2] + T["mf_distal"][2])
    assert abs(ends - at) > 0.005


def test_a_square_slab_is_held_as_its_thumb_closes_across_it(tmp_path):
    """A 2.4 x 9 x 9.5 cm slab (80 g) flat on the table, pinched across 9
    cm near the widest the pads open to: closing along its side, the
    thumb dragged it 4 cm and dropped it; across it, the slab is held."""
    path = tmp_path / "slab.obj"
    trimesh.creation.box([0.095, 0.09, 0.024]).export(path)
    got = grasp_mesh(
        str(path), mass=0.08, strategy="scored", disposition="table", seed=0
    )
    assert got.plan.grasp_type is GraspType.TIP_PINCH
    assert got.plan.primitive.size[1] == pytest.approx(0.09, abs=0.003)
    assert got.outcome.success, got.outcome.to_dict()
    assert got.outcome.slip < 0.005


def test_a_low_box_is_pinched_off_the_table(tmp_path):
    """A 3 x 5 x 13 cm block (120 g) lying flat on the table, which the
    wrap's thumb would meet on its top, is taken by the tip pinch and
    held through the lift and the hold."""
    path = tmp_path / "block.obj"
    trimesh.creation.box([0.13, 0.05, 0.03]).export(path)
    got = grasp_mesh(
        str(path), mass=0.12, strategy="scored", disposition="table", seed=0
    )
    chosen = got.presentation.choice["chosen"]
    assert chosen["presentation"] == "tip pinch from the table"
    assert chosen["grasp_type"] == "tip_pinch"
    o = got.outcome
    assert o.success, o.to_dict()
    assert o.contacts["th"] >= 1 and o.contacts["ff"] + o.contacts["mf"] >= 1


def test_experiments_default_to_the_published_grasps():
    """The tip pinch is ours: sweeps over grasp types run the published
    three unless a spec names it."""
    assert ExperimentSpec().grasp_types == [g.value for g in PUBLISHED_GRASPS]
    assert GraspType.TIP_PINCH not in PUBLISHED_GRASPS


def test_the_camera_pinches_a_low_box_off_the_table(tmp_path):
    """The same block, seen by the fixed camera (no graspable fit of its
    cloud: too thick for the lateral pinch, too flat for the wrap), is
    taken by the tip pinch on the box of the points it sees, and held."""
    from drake_vmc.perception.unknown_object import grasp_unknown_mesh

    path = tmp_path / "block.obj"
    trimesh.creation.box([0.13, 0.05, 0.03]).export(path)
    got = grasp_unknown_mesh(str(path), mass=0.12, disposition="table", seed=0)
    assert got.grasp_type is GraspType.TIP_PINCH
    assert got.candidates[0].kind.startswith("box")
    assert got.outcome.success, got.outcome.to_dict()


def test_a_sliver_the_pads_meet_is_no_box_to_pinch():
    """A pinch site 1.3 mm wide (the pads at a thin edge of a lumpy piece,
    measured on a procedural shape in its third rest) is not a candidate:
    it is thinner than any box (as one, it raised a ValueError)."""
    assert takes_tip_pinch((0.03, 0.04, 0.06))
    assert not takes_tip_pinch((0.03, 0.0013, 0.06))
    assert not takes_tip_pinch((0.03, 0.04, 0.0013))
