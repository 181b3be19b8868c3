"""The Python hand API: inverse kinematics, anthropometry, couplings, model-file errors, CLI export."""

import subprocess

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import prehensa
from conftest import REPO, random_configurations

# Table III.3 of the thesis (mm): segment lengths for a 120 mm middle finger.
TABLE_III_3 = {
    "thumb_proximal": 52.0, "thumb_distal": 22.0,
    "index_proximal": 54.0, "index_middle": 31.5, "index_distal": 21.4,
    "middle_proximal": 58.7, "middle_middle": 37.5, "middle_distal": 23.8,
    "ring_proximal": 53.8, "ring_middle": 36.4, "ring_distal": 23.6,
    "little_proximal": 45.0, "little_middle": 25.8, "little_distal": 20.5,
}

# Table TA1.10, FAA column: hand length (mm) by sex and percentile.
FAA_HAND_LENGTH = {("male", 5): 179, ("male", 50): 193, ("male", 95): 211,
                   ("female", 5): 165, ("female", 50): 180, ("female", 95): 197}


def test_default_hand_reproduces_table_iii_3():
    lengths = dict(prehensa.Hand.default().segment_lengths)
    for link, mm in TABLE_III_3.items():
        assert lengths[link] * 1e3 == pytest.approx(mm, abs=1e-9)


def test_ik_reaches_reachable_targets_and_respects_limits(hand):
    lim = hand.joint_limits
    starts = random_configurations(hand, 200, seed=31)
    worst = 0.0
    for q_true, q0 in zip(random_configurations(hand, 200, seed=32), starts):
        targets = hand.fingertip_positions(q_true)
        q, info = hand.inverse_kinematics(targets, q0, return_info=True)
        assert np.all(q >= lim[:, 0]) and np.all(q <= lim[:, 1])
        worst = max(worst, np.linalg.norm(hand.fingertip_positions(q) - targets, axis=1).max())
        assert info["converged"]
    print(f"worst IK fingertip error {worst:.3e} m")
    assert worst <= 1e-6


def test_ik_on_unreachable_target_stays_in_limits_and_says_so():
    hand = prehensa.Hand.default()
    targets = hand.fingertip_positions(np.zeros(20))
    targets[1] += [0.5, 0.0, 0.0]  # half a metre beyond the extended index
    q, info = hand.inverse_kinematics(targets, return_info=True)
    lim = hand.joint_limits
    assert np.all(q >= lim[:, 0]) and np.all(q <= lim[:, 1])
    assert not info["converged"] and info["errors"][1] > 0.4


@pytest.mark.parametrize("sex,percentile", sorted(FAA_HAND_LENGTH))
def test_anthropometric_hands_scale_consistently(sex, percentile):
    hand = prehensa.Hand.from_anthropometry("right", sex=sex, percentile=percentile)
    hl = FAA_HAND_LENGTH[(sex, percentile)] * 1e-3
    assert hand.hand_length == pytest.approx(hl, abs=1e-12)
    length, width, _ = hand.palm_size
    assert width / hl == pytest.approx(0.44, abs=1e-12)  # annex A.1 §4
    lengths = dict(hand.segment_lengths)
    assert lengths["index_proximal"] / hl == pytest.approx(0.245, abs=1e-12)
    assert lengths["middle_proximal"] / hl == pytest.approx(0.266, abs=1e-12)
    # Geometrically similar hands: every fingertip at q = 0 scales with hand length.
    reference = prehensa.Hand.from_anthropometry("right", hand_length=0.2)
    q = np.zeros(20)
    np.testing.assert_allclose(hand.fingertip_positions(q), reference.fingertip_positions(q) * hl / 0.2, atol=1e-14)
    # Extended middle finger: wrist line (x = -palm/2) to tip is the hand length.
    tip = hand.fingertip_positions(q)[2]
    assert tip[0] + length / 2 == pytest.approx(hl, abs=1e-12)


def test_percentiles_order_hands():
    sizes = [prehensa.Hand.from_anthropometry(sex=s, percentile=p).hand_length for s in ("female", "male") for p in (5, 50, 95)]
    assert sizes[:3] == sorted(sizes[:3]) and sizes[3:] == sorted(sizes[3:])
    with pytest.raises(ValueError, match="percentile"):
        prehensa.Hand.from_anthropometry(sex="male", percentile=100)
    with pytest.raises(ValueError, match="hand length"):
        prehensa.Hand.from_anthropometry(hand_length=1.5)


def test_couplings_complete_a_five_sensor_glove():
    hand = prehensa.Hand.default()
    names = hand.joint_names
    q = np.full(20, np.nan)
    mask = np.zeros(20, dtype=bool)
    for f in ("index", "middle", "ring", "little"):
        q[names.index(f"{f}_mcp_flex")] = np.radians(30)
        mask[names.index(f"{f}_mcp_flex")] = True
    q[names.index("thumb_cmc_flex")] = np.radians(50)
    mask[names.index("thumb_cmc_flex")] = True
    out = hand.apply_couplings(q, mask)
    assert np.all(np.isfinite(out))
    assert out[names.index("index_pip")] == pytest.approx(np.radians(60))  # Eq. I-2
    assert out[names.index("index_dip")] == pytest.approx(np.radians(40))  # Eq. I-3
    mcp = 2 * (np.radians(50) - np.pi / 6)  # Eq. I-7
    assert out[names.index("thumb_mcp")] == pytest.approx(mcp)
    assert out[names.index("thumb_ip")] == pytest.approx(7 / 5 * mcp)  # Eq. I-4
    lim = hand.joint_limits
    assert np.all(out >= lim[:, 0]) and np.all(out <= lim[:, 1])


def test_bad_input_is_refused_with_a_clear_message(tmp_path):
    hand = prehensa.Hand.default()
    with pytest.raises(ValueError, match=r"q: expected shape \[20\]"):
        hand.fingertip_positions(np.zeros(19))
    with pytest.raises(ValueError, match="finite"):
        hand.fingertip_positions(np.full(20, np.nan))
    with pytest.raises(ValueError, match="unknown link 'wrist'"):
        hand.jacobian(np.zeros(20), "wrist")
    text = (REPO / "models" / "hand-default.toml").read_text()
    broken = tmp_path / "broken.toml"
    broken.write_text(text.replace("length_mm = 54.0,", "length_mm = -54.0,").replace("[ring]\n", "[ring]\ncolour = 1\n"))
    with pytest.raises(ValueError) as err:
        prehensa.Hand.load(broken)
    message = str(err.value)
    assert str(broken) in message and "index.proximal.length_mm" in message and "ring.colour" in message


def test_model_file_round_trip(tmp_path):
    hand = prehensa.Hand.from_anthropometry(sex="female", percentile=50)
    path = tmp_path / "female.toml"
    path.write_text(hand.to_toml())
    again = prehensa.Hand.load(path)
    q = random_configurations(hand, 1, seed=1)[0]
    np.testing.assert_allclose(again.fingertip_positions(q), hand.fingertip_positions(q), atol=1e-12)


@pytest.mark.parametrize("fmt", ["urdf", "mjcf", "toml"])
def test_cli_export(prehensa_bin, tmp_path, fmt):
    out = tmp_path / f"hand.{fmt}"
    subprocess.run([str(prehensa_bin), "export", "--hand", "left", "--sex", "female", "--percentile", "5",
                    "--format", fmt, "--out", str(out)], check=True)
    hand = prehensa.Hand.from_anthropometry("left", sex="female", percentile=5)
    q = random_configurations(hand, 1, seed=2)[0]
    ours = hand.forward_kinematics(q)
    if fmt == "urdf":
        # The CLI's file is the hand the API builds: every link where Pinocchio puts it.
        model = pin.buildModelFromUrdf(str(out))
        data = model.createData()
        q_pin = np.zeros(model.nq)
        for name, value in zip(hand.joint_names, q):
            q_pin[model.joints[model.getJointId(name)].idx_q] = value
        pin.framesForwardKinematics(model, data, q_pin)
        for link, pose in ours.items():
            np.testing.assert_allclose(data.oMf[model.getFrameId(link, pin.BODY)].homogeneous, pose, atol=1e-9, err_msg=link)
    elif fmt == "mjcf":
        m = mujoco.MjModel.from_xml_path(str(out))
        d = mujoco.MjData(m)
        d.qpos[[m.jnt_qposadr[m.joint(n).id] for n in hand.joint_names]] = q
        mujoco.mj_kinematics(m, d)
        bodies = {m.body(i).name for i in range(m.nbody)}
        # The massless MCP/CMC connectors are folded into their children in the MJCF.
        assert {link for link in ours if link not in bodies} == {f"{f}_mcp_link" for f in ("index", "middle", "ring", "little")} | {"thumb_cmc_link"}
        for link, pose in ((link, pose) for link, pose in ours.items() if link in bodies):
            b = m.body(link).id
            np.testing.assert_allclose(d.xpos[b], pose[:3, 3], atol=1e-9, err_msg=link)
            np.testing.assert_allclose(d.xmat[b].reshape(3, 3), pose[:3, :3], atol=1e-9, err_msg=link)
    else:
        again = prehensa.Hand.load(out, side="left")
        np.testing.assert_allclose(again.fingertip_positions(q), hand.fingertip_positions(q), atol=1e-12)


def test_cli_reports_bad_arguments(prehensa_bin, tmp_path):
    r = subprocess.run([str(prehensa_bin), "export", "--format", "stl", "--out", str(tmp_path / "x")], capture_output=True, text=True)
    assert r.returncode != 0 and "--format: expected urdf, mjcf or toml" in r.stderr
    r = subprocess.run([str(prehensa_bin), "export", "--model", str(tmp_path / "none.toml"), "--format", "urdf",
                        "--out", str(tmp_path / "x")], capture_output=True, text=True)
    assert r.returncode != 0 and "none.toml" in r.stderr and "cannot read" in r.stderr
