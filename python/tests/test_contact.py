"""Frictional contact against closed-form mechanics: the block on an incline (friction angle,
sliding acceleration g (sin θ − μ cos θ)) and the vertical two-finger pinch (held iff
2 μ F ≥ m g)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import prehensa
from prehensa import experiments

G = 9.81


@pytest.mark.parametrize("mu", [0.2, 0.5, 0.9])
def test_incline_friction_angle(mu: float) -> None:
    critical = math.atan(mu)
    below = experiments.incline(critical - math.radians(1.0), mu)
    above = experiments.incline(critical + math.radians(1.0), mu)
    assert not below["sliding"] and abs(below["displacement"]) < 1e-6
    assert above["sliding"]
    assert below["converged"] and above["converged"]


@pytest.mark.parametrize("angle_deg,mu,mu_dynamic", [(30, 0.3, 0.3), (45, 0.5, 0.4), (60, 0.0, None), (35, 0.6, 0.5)])
def test_incline_sliding_acceleration(angle_deg: float, mu: float, mu_dynamic) -> None:
    theta = math.radians(angle_deg)
    r = experiments.incline(theta, mu, mass=2.0, duration=0.5, mu_dynamic=mu_dynamic)
    md = mu if mu_dynamic is None else mu_dynamic
    expected = G * (math.sin(theta) - md * math.cos(theta))
    if math.tan(theta) <= mu:
        assert not r["sliding"]
        return
    assert r["sliding"]
    assert r["acceleration"] == pytest.approx(expected, rel=1e-6)
    if mu_dynamic is None:
        # Positions follow x = a t (t + h) / 2 of semi-implicit Euler under a constant force.
        t = np.asarray(r["time"])
        h = t[0]
        np.testing.assert_allclose(r["position"], expected * t * (t + h) / 2, rtol=1e-5, atol=1e-9)
    assert r["max_penetration"] < 1e-8
    print(f"\nincline {angle_deg}° μs={mu} μd={md}: a = {r['acceleration']:.9f} vs {expected:.9f} m/s²")


def test_static_friction_above_dynamic_sticks_then_slides() -> None:
    # tan 30° = 0.577: sticks with μs = 0.6, slides with μs = 0.55 even though μd = 0.5 either way.
    theta = math.radians(30)
    assert not experiments.incline(theta, 0.6, mu_dynamic=0.5)["sliding"]
    r = experiments.incline(theta, 0.55, mu_dynamic=0.5)
    assert r["sliding"] and r["acceleration"] == pytest.approx(G * (0.5 - 0.5 * math.cos(theta)), rel=1e-6)


def test_incline_refuses_bad_input() -> None:
    with pytest.raises(ValueError, match="mu"):
        experiments.incline(0.3, 0.4, mu_dynamic=0.5)
    with pytest.raises(ValueError, match="angle"):
        experiments.incline(2.0, 0.4)


def test_pinch_threshold() -> None:
    mass, threshold = 0.1, 0.4
    grip = mass * G / (2 * threshold)
    # The closed form says μ* = m g / (2 F): the simulation must put the threshold within ±2.5 %.
    slipped = experiments.pinch(0.975 * threshold, grip, mass, duration=1.0)
    held = experiments.pinch(1.025 * threshold, grip, mass, duration=1.0)
    assert not slipped["held"] and slipped["slip"] > 0.05
    assert held["held"] and held["slip"] < 5e-3 and held["final_speed"] < 1e-3
    assert held["unconverged_steps"] == 0
    print(f"\npinch μ*={threshold}: 0.9 μ* slipped {slipped['slip']:.3f} m, 1.1 μ* held (slip {held['slip'] * 1e3:.2f} mm)")


def test_step_report_carries_friction_and_solver_outcome() -> None:
    # A cube at rest on a plane tilted by θ < atan μ: its contacts carry, in closed form, the
    # weight's normal part m g cos θ as normal force and its slope part m g sin θ as friction.
    theta, mass = math.radians(15), 0.5
    tilt = np.eye(4)
    tilt[:3, :3] = [[math.cos(theta), 0, math.sin(theta)], [0, 1, 0], [-math.sin(theta), 0, math.cos(theta)]]
    scene = prehensa.Scene()
    scene.add_fixed("slope", shape="plane", pose=tilt, material="steel")
    cube = tilt.copy()
    cube[:3, 3] = tilt[:3, :3] @ [0.0, 0.0, 0.025]
    scene.add_body("cube", shape="box", size=(0.05, 0.05, 0.05), mass=mass, pose=cube, material="steel")
    sim = prehensa.Simulation(scene)
    report = sim.step(200)
    c = report.contacts
    assert len(c) == 4 and set(c["status"]) == {"stick"}
    assert report.solver_converged and report.solver_sweeps >= 1 and 0.0 <= report.solver_residual <= 1e-6
    weight = mass * G
    assert c["force"].sum() == pytest.approx(weight * math.cos(theta), rel=1e-6)
    assert np.linalg.norm(c["friction"].sum(axis=0)) == pytest.approx(weight * math.sin(theta), rel=1e-6)


def test_power_grasp_holds_and_releases() -> None:
    r = experiments.power_grasp(mass=0.3, duration=1.0)
    assert r["held"] and r["dropped"]
    # Measured over this 1 s hold: drift 3.5e-7 m, penetration 1.1e-9 m (docs/contact.md); the
    # bounds leave a 15× margin on the drift and allow 0.1 µm of penetration.
    assert r["drift"] < 5e-6 and r["max_penetration"] < 1e-7
    assert r["mean_contacts"] > 20 and r["unconverged_steps"] == 0
    print(f"\npower grasp 1 s: drift {r['drift']:.2e} m, penetration {r['max_penetration']:.2e} m, "
          f"{r['mean_contacts']:.0f} contacts, grip {r['grip_force']:.1f} N, median step {r['median_step_s'] * 1e6:.0f} µs")


def test_finger_flexion_presses_its_own_pads() -> None:
    r = experiments.finger_flexion("index", duration=1.0)
    assert r["contacts_at_rest"] == 0 and r["pad_contacts"] >= 3 and r["pad_force"] > 0.05
    assert 1e-4 < r["max_deformation"] < 1e-2 and r["fallbacks"] == 0
    assert np.all(np.asarray(r["angles"]) <= np.asarray(r["targets"]) + 1e-9)


def test_report_gathers_forces_per_pad_and_finger() -> None:
    hand = prehensa.Hand.default("right")
    scene = prehensa.Scene()
    palm = np.eye(4)
    palm[:3, :3] = np.diag([1.0, -1.0, -1.0])  # palm up
    palm[2, 3] = 0.5
    scene.add_hand(hand, "hand", palm_pose=palm)
    ball = np.eye(4)
    ball[:3, 3] = [0.04, 0.0, 0.5 + 0.045]
    scene.add_body("ball", shape="sphere", radius=0.01, mass=0.05, pose=ball)
    sim = prehensa.Simulation(scene)
    report = sim.step(300)
    assert report.pad_forces.dtype.names == ("name", "normal", "tangential", "contacts", "slipping")
    fingers = set(report.finger_forces["name"])
    assert fingers <= {f"hand/{f}" for f in ("thumb", "index", "middle", "ring", "little", "palm")}
    total_pads = report.pad_forces["normal"].sum()
    total_fingers = report.finger_forces["normal"].sum()
    assert total_pads == pytest.approx(total_fingers)
    assert total_pads > 0.0, report.finger_forces
