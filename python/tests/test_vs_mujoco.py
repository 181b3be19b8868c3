"""The side-by-side benchmark script runs, and both engines do what the comparison says they do
(timing is reported by the script, never asserted here)."""

from __future__ import annotations

import importlib.util
import pathlib

import prehensa

SCRIPT = pathlib.Path(__file__).resolve().parents[2] / "bench" / "vs_mujoco.py"


def load():
    spec = importlib.util.spec_from_file_location("vs_mujoco", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_hand_free_tracks_in_both_engines() -> None:
    vs = load()
    r = vs.hand_free(prehensa.Hand.default("right"), 100, 200)
    assert r["prehensa_max_joint_error_rad"] < 0.1 and r["mujoco_max_joint_error_rad"] < 0.1


def test_grasp_rigid_holds_in_both_engines() -> None:
    vs = load()
    r = vs.grasp_rigid(prehensa.Hand.default("right"), 50)
    assert r["prehensa_held"] and r["mujoco_held"]
    assert r["prehensa_max_penetration_m"] < 1e-5
    assert r["prehensa_drift_m"] < 1e-3
    print(f"\ngrasp-rigid: Prehensa penetration {r['prehensa_max_penetration_m']:.1e} m, MuJoCo {r['mujoco_max_penetration_m']:.1e} m")
