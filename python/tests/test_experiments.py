"""Virtual indentation experiments: closed-form checks and input errors."""

import numpy as np
import pytest

import prehensa
from prehensa.fem import TetMesh


def test_plate_on_a_block_is_uniaxial_compression():
    # ν = 0: no lateral coupling, so even with the base bonded F = E A d / h.
    mesh = TetMesh.box((0.01, 0.01, 0.005), 0.0025)
    r = prehensa.experiments.indent(mesh, 1e5, 0.0, "plate", depths=[1e-5, 3e-5])
    np.testing.assert_allclose(r["force"], 1e5 * 1e-4 * r["depth"] / 0.005, rtol=1e-9)
    np.testing.assert_allclose(r["contact_area"], 1e-4, rtol=1e-9)


def test_sphere_on_plane_curve_and_weight():
    r = prehensa.experiments.sphere_on_plane(radius=0.01, resolution=8, depths=np.linspace(0, 4e-4, 9))
    assert r["force"][0] == 0.0 and np.all(np.diff(r["force"]) >= 0)
    assert r["weight"] == pytest.approx(1100.0 * 4 / 3 * np.pi * 1e-6 * 9.81, rel=0.03)
    assert r["weight_depth"] is not None and 0 < r["weight_depth"] < 4e-4


def test_bad_experiment_inputs_are_refused():
    mesh = TetMesh.box((0.01, 0.01, 0.005), 0.0025)
    with pytest.raises(ValueError, match="Poisson"):
        prehensa.experiments.indent(mesh, 1e5, 0.5, depths=[1e-5])
    with pytest.raises(ValueError, match="radius"):
        prehensa.experiments.indent(mesh, 1e5, 0.3, "sphere", depths=[1e-5])
    with pytest.raises(ValueError, match="depths"):
        prehensa.experiments.indent(mesh, 1e5, 0.3, depths=[-1e-5])
    with pytest.raises(ValueError, match="inverted"):
        TetMesh.from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 2, 1, 3]])


def test_hand_pads_and_pad_compression():
    hand = prehensa.Hand.default()
    pads = hand.pads()
    assert len(pads) == 17 and sum(len(p["mesh"].tets) for p in pads) >= 1500
    pulp = next(p for p in pads if p["name"] == "index_distal_pad")
    assert pulp["link"] == "index_distal" and pulp["formulation"] == "anp"
    # The pad's compliance reproduces the full solve through the Python API as well.
    mesh, fixed = pulp["mesh"], pulp["fixed"]
    nodes, C = mesh.surface_compliance(pulp["young"], pulp["poisson"], fixed, pulp["formulation"])
    rng = np.random.default_rng(2)
    f = np.zeros((len(mesh.nodes), 3))
    f[nodes] = rng.normal(0, 0.01, (len(nodes), 3))
    u = mesh.solve_static(pulp["young"], pulp["poisson"], fixed, f, pulp["formulation"])
    np.testing.assert_allclose(C @ f[nodes].ravel(), u[nodes].ravel(), atol=1e-10 * np.abs(u).max())
    r = prehensa.experiments.pad_compression(hand, "index", "distal", [1e-3, 2.5e-3])
    # SPEC's < 5 N at 2.5 mm, and the measured 0.84 N at 1 mm and 4.34 N at 2.5 mm (docs/pads.md)
    # within 5 %.
    assert r["force"][1] < 5.0
    np.testing.assert_allclose(r["force"], [0.84, 4.34], rtol=0.05)
    with pytest.raises(ValueError, match="finger"):
        prehensa.experiments.pad_compression(hand, "toe", "distal", [1e-3])


def test_sphere_on_plane_on_the_thesis_mesh():
    # The thesis's sphere: 180 nodes, 200 skin triangles (unstructured).
    r = prehensa.experiments.sphere_on_plane(radius=0.01, nodes=180, depths=np.linspace(0, 1e-4, 6))
    assert r["nodes"] == 180 and r["tets"] > 600
    assert np.all(np.diff(r["force"]) > 0) and r["weight_depth"] is not None


def test_calibrate_pad_recovers_the_modulus_of_a_curve():
    hand = prehensa.Hand.default()
    depths = np.array([0.5e-3, 1e-3, 2e-3])
    curve = prehensa.experiments.pad_compression(hand, "index", "distal", depths)
    # Twice the force at every depth: twice the modulus, no misfit (force is linear in E).
    fit = prehensa.experiments.calibrate_pad(hand, "index", "distal", depths, 2 * curve["force"])
    assert abs(fit["young"] - 2 * 7e4) < 1e-6 * 7e4
    assert fit["rms_log_error"] < 1e-9
    np.testing.assert_allclose(fit["predicted_force"], 2 * curve["force"], rtol=1e-9)
