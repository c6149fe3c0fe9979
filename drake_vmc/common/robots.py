"""Our robot models: where they live, how to load them, joint conventions.

The models are the package ``drake_vmc.models`` (the repository's top-level
``models/`` folder, shipped inside the wheel); ``ConfigureParser`` makes
``package://drake_vmc/...`` resolve to it. Frames as in the package key
(``drake_vmc``): W world, F the UR10e flange, H the hand base.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

MODELS_DIR = Path(str(importlib.resources.files("drake_vmc.models")))

HAND_URL = "package://drake_vmc/shadow_hand/shadow_hand_right.urdf"
HAND_COUPLED_URL = "package://drake_vmc/shadow_hand/shadow_hand_right_coupled.urdf"
UR10E_URL = "package://drake_vmc/ur10e/ur10e.urdf"

# Shadow's joint order (the order of every 24-vector in this package).
HAND_JOINT_NAMES: tuple[str, ...] = (
    "rh_WRJ2",
    "rh_WRJ1",
    "rh_FFJ4",
    "rh_FFJ3",
    "rh_FFJ2",
    "rh_FFJ1",
    "rh_MFJ4",
    "rh_MFJ3",
    "rh_MFJ2",
    "rh_MFJ1",
    "rh_RFJ4",
    "rh_RFJ3",
    "rh_RFJ2",
    "rh_RFJ1",
    "rh_LFJ5",
    "rh_LFJ4",
    "rh_LFJ3",
    "rh_LFJ2",
    "rh_LFJ1",
    "rh_THJ5",
    "rh_THJ4",
    "rh_THJ3",
    "rh_THJ2",
    "rh_THJ1",
)

# The distal joints the real hand drives together (J0 = J1 + J2): J1 follows J2.
COUPLED_JOINTS: tuple[tuple[str, str], ...] = tuple(
    (f"rh_{f}J1", f"rh_{f}J2") for f in ("FF", "MF", "RF", "LF")
)

_COUPLED_INDICES = tuple(
    (HAND_JOINT_NAMES.index(j1), HAND_JOINT_NAMES.index(j2))
    for j1, j2 in COUPLED_JOINTS
)

UR10E_JOINT_NAMES: tuple[str, ...] = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)

# Flange -> hand base as on the published setup: rpy (pi/2, pi, pi/2), no
# offset.
X_FH = RigidTransform(RollPitchYaw(np.pi / 2, np.pi, np.pi / 2), np.zeros(3))


def digit_joint_indices(joint_names, digit: str) -> np.ndarray:
    """Indices into ``joint_names`` (Shadow names) of the joints that move
    ``digit`` (ff, mf, rf, lf, th; "wr" the wrist's)."""
    prefix = f"rh_{digit.upper()}J"
    return np.array([i for i, n in enumerate(joint_names) if n.startswith(prefix)], int)


def coupled_reference(q: np.ndarray) -> np.ndarray:
    """The one coupling rule: references for the real hand, whose J1 and J2
    are driven together, J1 = J2 = (J1 + J2)/2 (keeps the commanded
    J0 = J1 + J2). ``q`` is a 24-vector in Shadow order; returns a copy."""
    q = np.array(q, dtype=float)
    for a, b in _COUPLED_INDICES:
        q[a] = q[b] = 0.5 * (q[a] + q[b])
    return q


# The tendon's share of a finger's J1/J2 pair gain, s = k_t / (k_t + k_c)
# (``tendon_reference_matrices``): 0.75, a coupling spring a third
# of the tendon's stiffness, so that a middle phalanx stopped on the object
# lets the distal curl on to three quarters of J0 (the whole of it would
# leave the free finger's split undetermined, half of it is no tendon).
TENDON_SPLIT = 0.75


def tendon_reference_matrices(
    actuated_joints: list[str], split: float
) -> tuple[np.ndarray, np.ndarray]:
    """(G_r, G_q), each (len(actuated_joints), 24): the desired positions
    ``G_r r + G_q q`` of a hand with independent J1 and J2 driven as by a
    tendon, from the references r and the hand's positions q (24, Shadow
    order). One tendon pulls J0 = r_J1 + r_J2 on both joints with
    stiffness k_t and a spring k_c pulls them together; as each joint's
    position loop (gain k_t + k_c) that is ``q_d,J1 = s (J0 − q_J2) + (1 −
    s) q_J2`` and symmetrically for J2, ``split`` s = k_t / (k_t + k_c) in
    (0.5, 1): free, the joints settle at J0/2 each; a joint stopped on the
    object leaves the other the rest of J0 (s of it)."""
    G_r = np.zeros((len(actuated_joints), len(HAND_JOINT_NAMES)))
    G_q = np.zeros_like(G_r)
    other = {}
    for j1, j2 in COUPLED_JOINTS:
        other[j1], other[j2] = j2, j1
    for row, name in enumerate(actuated_joints):
        col = HAND_JOINT_NAMES.index(name)
        if name in other:
            o = HAND_JOINT_NAMES.index(other[name])
            G_r[row, col] = G_r[row, o] = split
            G_q[row, o] = 1.0 - 2.0 * split
        else:
            G_r[row, col] = 1.0
    return G_r, G_q


def coupled_reference_matrix(actuated_joints: list[str]) -> np.ndarray:
    """(len(actuated_joints), 24): ``coupled_reference`` as a matrix whose
    rows are the coupled hand's actuated joints (J2 carries the pair)."""
    G = np.zeros((len(actuated_joints), len(HAND_JOINT_NAMES)))
    pair = {j2: j1 for j1, j2 in COUPLED_JOINTS}
    for row, name in enumerate(actuated_joints):
        col = HAND_JOINT_NAMES.index(name)
        if name in pair:
            G[row, col] = G[row, HAND_JOINT_NAMES.index(pair[name])] = 0.5
        else:
            G[row, col] = 1.0
    return G


def ConfigureParser(parser: Parser) -> Parser:
    """Registers ``package://drake_vmc/...`` (our ``models/`` folder)."""
    if not (MODELS_DIR / "package.xml").exists():
        raise FileNotFoundError(
            f"drake_vmc models not found at {MODELS_DIR}: the installation is "
            "incomplete (reinstall drake_vmc)"
        )
    package_map = parser.package_map()
    if not package_map.Contains("drake_vmc"):
        package_map.Add("drake_vmc", str(MODELS_DIR))
    return parser


def AddShadowHand(
    plant: MultibodyPlant,
    *,
    coupled: bool,
    X_WH: RigidTransform | None = None,
    name: str = "shadow_hand",
    hydroelastic: bool = True,
) -> ModelInstanceIndex:
    """Adds the right Shadow Hand and welds its base (``rh_forearm``) to the
    world at X_WH.

    ``coupled=True`` loads the variant whose distal J1 mimics J2 (coupler
    constraints: needs a discrete-time plant); ``False`` the variant with 24
    independent joints used for the virtual replica. Pass ``X_WH=None`` to
    leave the base free (e.g. to weld it to an arm yourself).
    ``hydroelastic=False`` drops the compliant-hydroelastic declarations (the
    geometry keeps point-contact properties): registering the pads' volume
    meshes costs ~60 ms, wasted on a plant that only does kinematics.
    """
    parser = ConfigureParser(Parser(plant))
    url = HAND_COUPLED_URL if coupled else HAND_URL
    if hydroelastic:
        (hand,) = parser.AddModels(url=url)
    else:
        path = MODELS_DIR / url.removeprefix("package://drake_vmc/")
        text = path.read_text().replace("<drake:compliant_hydroelastic/>", "")
        (hand,) = parser.AddModelsFromString(text, "urdf")
    if name != "shadow_hand":
        plant.RenameModelInstance(hand, name)
    if X_WH is not None:
        plant.WeldFrames(
            plant.world_frame(), plant.GetFrameByName("rh_forearm", hand), X_WH
        )
    return hand


def AddUr10eWithHand(
    plant: MultibodyPlant,
    *,
    X_WB: RigidTransform | None = None,
    coupled: bool = True,
) -> tuple[ModelInstanceIndex, ModelInstanceIndex]:
    """Adds the UR10e with its base at X_WB and the hand on the flange
    (``AddShadowHand``'s ``coupled``: its J1 mimicking J2, or 24 joints)."""
    parser = ConfigureParser(Parser(plant))
    (arm,) = parser.AddModels(url=UR10E_URL)
    plant.WeldFrames(
        plant.world_frame(),
        plant.GetFrameByName("base_link", arm),
        X_WB if X_WB is not None else RigidTransform(),
    )
    hand = AddShadowHand(plant, coupled=coupled)
    plant.WeldFrames(
        plant.GetFrameByName("flange", arm),
        plant.GetFrameByName("rh_forearm", hand),
        X_FH,
    )
    return arm, hand


def joint_position_indices(
    plant: MultibodyPlant, model: ModelInstanceIndex, names: tuple[str, ...]
) -> np.ndarray:
    """Indices into the plant's q of the named single-DoF joints, in order."""
    return np.array(
        [plant.GetJointByName(n, model).position_start() for n in names], dtype=int
    )


def joint_velocity_indices(
    plant: MultibodyPlant, model: ModelInstanceIndex, names: tuple[str, ...]
) -> np.ndarray:
    """Indices into the plant's v of the named single-DoF joints, in order."""
    return np.array(
        [plant.GetJointByName(n, model).velocity_start() for n in names], dtype=int
    )


def joint_limits(
    plant: MultibodyPlant, model: ModelInstanceIndex, names: tuple[str, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper position limits of the named joints."""
    lo = [plant.GetJointByName(n, model).position_lower_limits()[0] for n in names]
    hi = [plant.GetJointByName(n, model).position_upper_limits()[0] for n in names]
    return np.array(lo), np.array(hi)
