"""The side-by-side benchmark script runs, and both engines do what the comparison says they do
(timing is reported by the script, never asserted here)."""

from __future__ import annotations

import importlib.util
import pathlib
import xml.etree.ElementTree as ET

import prehensa

SCRIPT = pathlib.Path(__file__).resolve().parents[2] / "bench" / "vs_mujoco.py"


def load():
    spec = importlib.util.spec_from_file_location("vs_mujoco", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


FIELDS = {"name", "prehensa_engine_median_s", "mujoco_engine_median_s", "engine_ratio", "prehensa_median_s", "mujoco_median_s", "ratio"}


def test_hand_free_tracks_in_both_engines() -> None:
    vs = load()
    r = vs.hand_free(prehensa.Hand.default("right"), 100, 200, repeats=1)
    assert FIELDS <= set(r)
    # Both engines track the same targets the same way (the exported MJCF excludes the hand's
    # own pairs), so the script gives a ratio.
    assert r["prehensa_max_joint_error_rad"] < 0.1 and r["mujoco_max_joint_error_rad"] < 0.1
    assert r["behaviour_agrees"] and r["refused"] is None and r["engine_ratio"] is not None
    # The engine-only run (one call, targets from arrays) tracks like the step-by-step one.
    assert r["prehensa_engine_run_max_joint_error_rad"] < 0.1


def test_no_ratio_when_the_engines_disagree() -> None:
    vs = load()
    entry = {"prehensa_engine_median_s": 1.0, "mujoco_engine_median_s": 2.0, "mujoco_matched_engine_median_s": 2.0, "prehensa_median_s": 1.0, "mujoco_median_s": 1.0}
    refused = vs.ratios(dict(entry), False, "drift differs")
    assert refused["engine_ratio"] is None and refused["ratio"] is None and refused["refused"] == "drift differs"
    assert vs.ratios(dict(entry), True, "")["engine_ratio"] == 0.5


def test_grasp_rigid_holds_in_both_engines() -> None:
    vs = load()
    r = vs.grasp(prehensa.Hand.default("right"), 50, repeats=1)
    assert FIELDS <= set(r) and r["behaviour_agrees"]
    assert r["prehensa_held"] and r["mujoco_held"]
    assert r["prehensa_max_penetration_m"] < 1e-5
    assert r["prehensa_drift_m"] < 1e-3
    print(f"\ngrasp-rigid: Prehensa penetration {r['prehensa_max_penetration_m']:.1e} m, MuJoCo {r['mujoco_max_penetration_m']:.1e} m")


def test_flex_pads_are_the_hand_pads() -> None:
    """The `grasp-soft-vs-flex` MuJoCo side carries each pad as a volumetric flex with the same
    tetrahedra, material and bone-fixed nodes (pinned: no degrees of freedom) as Prehensa's pad."""
    import mujoco

    vs = load()
    hand = prehensa.Hand.default("right")
    pads = hand.pads()
    m = vs.mujoco_model(hand, vs.grasp_layout(hand)["palm"], flexes=True)
    assert m.nflex == len(pads) and m.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    by_name = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_FLEX, i): i for i in range(m.nflex)}
    free = 0
    for pad in pads:
        i = by_name[pad["name"]]
        mesh = pad["mesh"]
        assert m.flex_dim[i] == 3 and m.flex_elemnum[i] == len(mesh.tets) and m.flex_vertnum[i] == len(mesh.nodes)
        # Pinned vertices sit in the phalanx's own body; the free ones get their own bodies.
        vertex_bodies = m.flex_vertbodyid[m.flex_vertadr[i]: m.flex_vertadr[i] + m.flex_vertnum[i]]
        link = m.body(pad["link"]).id
        assert set(vertex_bodies[pad["fixed"]]) == {link}
        free += len(mesh.nodes) - len(pad["fixed"])
    # The 26 hand DOFs and three translations per free pad node.
    assert m.nv == 26 + 3 * free
    # The same material, written as MuJoCo's flex elasticity.
    root = ET.fromstring(hand.to_mjcf())
    vs.pad_flexes(root, hand)
    written = {f.get("name"): f.find("elasticity") for f in root.iter("flexcomp")}
    for pad in pads:
        assert float(written[pad["name"]].get("young")) == pad["young"] and float(written[pad["name"]].get("poisson")) == pad["poisson"]
