"""The exported MJCF in MuJoCo: same bodies, joints and positions as our kinematics."""

import mujoco
import numpy as np

from conftest import random_configurations


def mujoco_model(hand):
    return mujoco.MjModel.from_xml_string(hand.to_mjcf())


CONNECTORS = {f"{f}_mcp_link" for f in ("index", "middle", "ring", "little")} | {"thumb_cmc_link"}


def test_names_match_the_urdf(hand):
    m = mujoco_model(hand)
    bodies = {m.body(i).name for i in range(1, m.nbody)}
    # The massless connectors are folded into their child (its body carries both joints).
    assert bodies == set(hand.link_names) - CONNECTORS
    assert [m.joint(i).name for i in range(m.njnt)] == hand.joint_names


def test_body_positions_match(hand):
    m = mujoco_model(hand)
    d = mujoco.MjData(m)
    qadr = [m.jnt_qposadr[m.joint(n).id] for n in hand.joint_names]
    worst_pos = worst_rot = 0.0
    for q in random_configurations(hand, 1000, seed=21):
        d.qpos[qadr] = q
        mujoco.mj_kinematics(m, d)
        ours = hand.forward_kinematics(q)
        for link, pose in ours.items():
            if link in CONNECTORS:
                continue
            b = m.body(link).id
            worst_pos = max(worst_pos, np.abs(d.xpos[b] - pose[:3, 3]).max())
            worst_rot = max(worst_rot, np.abs(d.xmat[b].reshape(3, 3) - pose[:3, :3]).max())
    print(f"max body position error {worst_pos:.3e} m, rotation {worst_rot:.3e}")
    assert worst_pos <= 1e-9
    assert worst_rot <= 1e-9


def test_masses_match(hand):
    m = mujoco_model(hand)
    # No placeholder masses: the massless connectors are folded into their children.
    assert abs(m.body_mass.sum() - hand.total_mass) < 1e-12


def test_the_hands_own_shapes_never_collide_in_mujoco_either(hand):
    # Prehensa tests no pair of one articulation's shapes (self-collision off); the export
    # excludes the same pairs, so a fist makes no contact in MuJoCo either.
    m = mujoco_model(hand)
    d = mujoco.MjData(m)
    qadr = [m.jnt_qposadr[m.joint(n).id] for n in hand.joint_names]
    d.qpos[qadr] = hand.joint_limits[:, 1]
    mujoco.mj_forward(m, d)
    assert d.ncon == 0


def _free_model(hand):
    """The hand's MJCF with a free palm, as the side-by-side benchmark uses it."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring(hand.to_mjcf())
    root.find("worldbody").find("body").insert(0, ET.Element("freejoint", name="palm_free"))
    return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))


def test_mass_matrix_and_bias_forces_match_mujoco(hand):
    """MuJoCo's `mj_fullM` and `qfrc_bias` on the exported MJCF against our CRBA and RNEA, fixed
    palm and free palm, at random configurations and velocities, to 1e-9 relative."""
    rng = np.random.default_rng(4)
    fixed = mujoco_model(hand)
    free = _free_model(hand)
    worst_m = worst_b = 0.0
    for q in random_configurations(hand, 50, seed=31):
        v = rng.normal(0.0, 2.0, 20)
        # Palm fixed.
        d = mujoco.MjData(fixed)
        qadr = [fixed.jnt_qposadr[fixed.joint(n).id] for n in hand.joint_names]
        dadr = [fixed.jnt_dofadr[fixed.joint(n).id] for n in hand.joint_names]
        d.qpos[qadr], d.qvel[dadr] = q, v
        mujoco.mj_forward(fixed, d)
        full = np.zeros((fixed.nv, fixed.nv))
        mujoco.mj_fullM(fixed, d, full)
        ours = hand.mass_matrix(q)
        worst_m = max(worst_m, np.abs(full[np.ix_(dadr, dadr)] - ours).max() / np.abs(ours).max())
        bias = hand.bias_forces(q, v, (0.0, 0.0, -9.81))
        worst_b = max(worst_b, np.abs(d.qfrc_bias[dadr] - bias).max() / np.abs(bias).max())
        # Palm free: MuJoCo's free joint takes the linear velocity in the world frame, ours in the
        # palm frame (Pinocchio's layout), so v_mj = T v_ours with T = diag(R, I, I).
        palm = np.eye(4)
        palm[:3, :3] = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        if np.linalg.det(palm[:3, :3]) < 0:
            palm[:3, 0] *= -1
        palm[:3, 3] = rng.normal(0.0, 0.3, 3)
        twist = rng.normal(0.0, 1.0, 6)
        d = mujoco.MjData(free)
        qadr = [free.jnt_qposadr[free.joint(n).id] for n in hand.joint_names]
        dadr = [free.jnt_dofadr[free.joint(n).id] for n in hand.joint_names]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, palm[:3, :3].flatten())
        d.qpos[:3], d.qpos[3:7], d.qpos[qadr] = palm[:3, 3], quat, q
        r = palm[:3, :3]
        d.qvel[:3], d.qvel[3:6], d.qvel[dadr] = r @ twist[:3], twist[3:], v
        mujoco.mj_forward(free, d)
        full = np.zeros((free.nv, free.nv))
        mujoco.mj_fullM(free, d, full)
        order = [0, 1, 2, 3, 4, 5] + dadr
        t = np.eye(26)
        t[:3, :3] = r
        m_mj = full[np.ix_(order, order)]
        ours = hand.mass_matrix_floating(q)
        worst_m = max(worst_m, np.abs(t.T @ m_mj @ t - ours).max() / np.abs(ours).max())
        # b_ours = Tᵀ (b_mj + M_mj Ṫ v_ours), Ṫ v_ours = (R (ω × v_palm), 0, 0).
        tdot_v = np.zeros(26)
        tdot_v[:3] = r @ np.cross(twist[3:], twist[:3])
        bias = hand.bias_forces_floating(palm, q, np.concatenate([twist, v]), (0.0, 0.0, -9.81))
        b_mj = t.T @ (d.qfrc_bias[order] + m_mj @ tdot_v)
        worst_b = max(worst_b, np.abs(b_mj - bias).max() / np.abs(bias).max())
    print(f"\nmass matrix vs mj_fullM: {worst_m:.2e} relative; bias forces vs qfrc_bias: {worst_b:.2e} relative")
    assert worst_m <= 1e-9 and worst_b <= 1e-9
