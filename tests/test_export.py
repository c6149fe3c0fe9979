"""A plan a real robot can run: the exported trajectories and poses parse
back to the plan's references, are ROS 2 messages and nothing else, keep
the joints' limits, and replayed through the station hold as the plan
does."""

import dataclasses
import json

import numpy as np
import pytest
import yaml
from conftest import run_cli
from pydrake.systems.primitives import TrajectorySource

from drake_vmc.common.robots import HAND_JOINT_NAMES, UR10E_JOINT_NAMES
from drake_vmc.station.export import (
    arm_limits,
    export_grasp,
    hand_limits,
    read_joint_trajectory,
    write_export,
)
from drake_vmc.station.setup import resolve_station
from drake_vmc.station.trial import grasp_scenario, run_trial
from drake_vmc.vmc.closure_replay import replay_trajectory

TIME = {"sec", "nanosec"}
HEADER = {"stamp", "frame_id"}
POINT = {"positions", "velocities", "accelerations", "effort", "time_from_start"}


@pytest.fixture(scope="module")
def exported(middle_plans, tmp_path_factory):
    plan = middle_plans["medium_wrap"]
    setup = resolve_station(grasp_scenario(plan), plan)
    grasp = export_grasp(setup)
    folder = tmp_path_factory.mktemp("export")
    write_export(grasp, folder)
    return plan, setup, grasp, folder


def test_plan_trajectory_is_the_stations_replay_coupled(middle_plans):
    plan = middle_plans["power_sphere"]
    mine = plan.trajectory(2.0, start_time=1.1)
    theirs = replay_trajectory(plan, 1.1, 2.0, True)
    times = np.array(theirs.get_segment_times())
    np.testing.assert_array_equal(mine.get_segment_times(), times)
    for t in times:
        q = mine.value(t).ravel()
        for j1, j2 in (("rh_FFJ1", "rh_FFJ2"), ("rh_LFJ1", "rh_LFJ2")):
            a, b = HAND_JOINT_NAMES.index(j1), HAND_JOINT_NAMES.index(j2)
            r = theirs.value(t).ravel()
            assert q[a] == q[b] == pytest.approx(0.5 * (r[a] + r[b]), abs=1e-15)
    # Ends at the settled grasp and holds it.
    np.testing.assert_allclose(
        mine.value(mine.end_time()).ravel(), plan.coupled_reference(), atol=1e-12
    )


@pytest.mark.parametrize(
    "name, which",
    [
        ("hand_trajectory.yaml", ""),
        ("hand_trajectory.csv", ""),
        ("grasp.json", "hand_trajectory"),
    ],
)
def test_each_file_gives_the_hands_references_back(exported, name, which):
    plan, _, grasp, folder = exported
    names, times, q = read_joint_trajectory(folder / name, which)
    assert names == list(HAND_JOINT_NAMES)
    assert np.all(np.diff(times) > 0) and times[0] == 0.0
    want = np.column_stack([grasp.hand.value(t).ravel() for t in times])
    np.testing.assert_allclose(q, want, atol=1e-9, rtol=0)
    # The final point is the settled plan, J1/J2 coupled.
    np.testing.assert_allclose(q[:, -1], plan.coupled_reference(), atol=1e-9)


def test_the_arm_file_gives_its_path_back(exported):
    _, setup, grasp, folder = exported
    names, times, q = read_joint_trajectory(folder / "arm_trajectory.yaml")
    assert names == list(UR10E_JOINT_NAMES)
    np.testing.assert_allclose(q[:, 0], setup.arm.q_path[0], atol=1e-9)
    k = int(np.searchsorted(times, grasp.phases.close))
    np.testing.assert_allclose(q[:, k], setup.arm.q_path[-1], atol=1e-9)
    np.testing.assert_allclose(q[:, -1], setup.arm.q_lift[-1], atol=1e-9)


def test_the_yaml_files_are_ros2_messages_and_nothing_else(exported):
    folder = exported[3]
    for stem in ("hand_trajectory", "arm_trajectory"):
        msg = yaml.safe_load((folder / f"{stem}.yaml").read_text())
        assert set(msg) == {"header", "joint_names", "points"}
        assert set(msg["header"]) == HEADER and set(msg["header"]["stamp"]) == TIME
        for p in msg["points"]:
            assert set(p) == POINT and set(p["time_from_start"]) == TIME
            assert len(p["positions"]) == len(msg["joint_names"])
            assert len(p["velocities"]) in (0, len(msg["joint_names"]))
            assert 0 <= p["time_from_start"]["nanosec"] < 1_000_000_000
    for stem in ("grasp_pose", "pregrasp_pose"):
        msg = yaml.safe_load((folder / f"{stem}.yaml").read_text())
        assert set(msg) == {"header", "pose"}
        assert msg["header"]["frame_id"] == "base_link"
        assert set(msg["pose"]) == {"position", "orientation"}
        assert set(msg["pose"]["position"]) == {"x", "y", "z"}
        o = msg["pose"]["orientation"]
        assert set(o) == {"x", "y", "z", "w"}
        assert np.linalg.norm([o["x"], o["y"], o["z"], o["w"]]) == pytest.approx(1)


def test_the_grasp_pose_is_the_pregrasp_moved_along_the_approach(exported):
    _, setup, grasp, _ = exported
    d = grasp.X_BH_grasp.translation() - grasp.X_BH_pregrasp.translation()
    assert np.linalg.norm(d) == pytest.approx(
        setup.scenario.validation.approach_distance
    )
    assert grasp.X_BH_grasp.rotation().IsNearlyEqualTo(
        grasp.X_BH_pregrasp.rotation(), 1e-12
    )


def test_what_is_exported_keeps_the_joint_limits(exported):
    _, _, grasp, folder = exported
    for stem, lim in (
        ("hand_trajectory", hand_limits()),
        ("arm_trajectory", arm_limits()),
    ):
        _, times, q = read_joint_trajectory(folder / f"{stem}.yaml")
        assert np.all(q >= lim.lower[:, None] - 1e-12)
        assert np.all(q <= lim.upper[:, None] + 1e-12)
        if stem == "hand_trajectory":
            # Linear between points: each segment's speed.
            v = np.abs(np.diff(q, axis=1)) / np.diff(times)
            assert np.all(v <= lim.velocity[:, None] * (1 + 1e-6))
    msg = json.loads((folder / "grasp.json").read_text())["arm_trajectory"]
    v = np.array([p["velocities"] for p in msg["points"]]).T
    assert np.all(np.abs(v) <= arm_limits().velocity[:, None])
    # Slowed where the fingers would be too fast: the closure takes longer
    # than the station's 2 s replay.
    assert grasp.close_time > 2.0


def test_replaying_the_exported_trajectories_holds_as_the_plan_does(
    exported, middle_outcomes
):
    plan, setup, grasp, _ = exported
    scenario = dataclasses.replace(
        setup.scenario,
        hand_reference="input_port",
        arm_reference="input_port",
        validation=dataclasses.replace(
            setup.scenario.validation, close_time=grasp.close_time
        ),
    )
    out = run_trial(
        scenario,
        plan=plan,
        inputs={
            "hand_position_reference": TrajectorySource(grasp.hand),
            "arm_desired_state": TrajectorySource(grasp.arm, output_derivative_order=1),
        },
    )
    expected = middle_outcomes["medium_wrap"]
    print(f"\nexported replay: {out.reason} {out.slip * 1e3:.1f} mm")
    assert (out.success, out.reason) == (expected.success, expected.reason)


def test_cli_exports(tmp_path):
    r = run_cli(
        "plan",
        "box",
        "--size",
        "0.025",
        "0.075",
        "0.075",
        "--export",
        str(tmp_path / "x"),
    )
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in (tmp_path / "x").iterdir())
    assert names == sorted(
        [
            "hand_trajectory.yaml",
            "arm_trajectory.yaml",
            "grasp_pose.yaml",
            "pregrasp_pose.yaml",
            "grasp.json",
            "hand_trajectory.csv",
            "arm_trajectory.csv",
        ]
    )
