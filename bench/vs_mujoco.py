#!/usr/bin/env python3
"""Prehensa and MuJoCo side by side, in the same process, on the same scenes and trajectories.

Scenes (see bench/README.md for how they are matched and what differs):

- ``hand-free``: the right hand, palm coupled to a moving target, 20 joints following sinusoidal
  targets (35 % of their range), touching nothing. Bone capsules only on both sides (Prehensa's
  pads off), so both engines integrate the same 26-DOF tree.
- ``grasp-rigid``: the same hand, bone capsules only, closes on a 0.3 kg steel cylinder lying on
  two supports, lifts it 5 cm and holds it; the hold is timed.
- ``grasp-soft-vs-flex``: the same grasp with the padded hand: Prehensa's 17 FEM pads against the
  same tetrahedra as MuJoCo volumetric flexes (``flexcomp dim="3"``, same E and ν, the nodes
  Prehensa fixes to the bone pinned to the phalanx), under MuJoCo's ``discrete`` integrator.

Both engines step at 1 ms with the same bodies, inertias, capsules, friction (skin–steel 0.6) and
gains: Prehensa's designed joint PD (Table III.4 rule) becomes MuJoCo ``position`` actuators with
the same ``kp`` and ``kv`` and the same 5 % joint damping; Prehensa's palm 6D spring (ω0 = ωe/20,
ξ = 1) becomes a weld equality to a mocap body with ``solref = (1/ω0, 1)``, MuJoCo's critically
damped constraint at the same natural frequency. The exported MJCF excludes the hand's own shape
pairs, as Prehensa never tests them (no self-collision).

Two timings per engine:

- engine-only: N steps in one call with the targets of every step given as arrays — Prehensa's
  ``Simulation.run`` (the Rust step loop) and MuJoCo's ``rollout`` (its C loop, controls and mocap
  per step) — the call's wall time divided by N; same N, same warm-up, runs alternating between
  the engines, median over the repeats. MuJoCo runs twice: with its defaults (Newton, 100
  iterations, tolerance 1e-8) and with a budget like ours (PGS — projected Gauss–Seidel, the
  method closest to our block Gauss–Seidel — 200 iterations, tolerance 1e-6; MuJoCo's tolerance
  is on the relative cost improvement, ours on the contact law's residual in m/s).
- Python-level: one step per Python call with its targets, median over the timed steps.

Behaviour is measured on the Python-level runs (tracking error, grip, drift, penetration on the
object's pairs only). When the two engines' behaviour differs beyond ``BEHAVIOUR_BOUNDS`` the
script prints no ratio for that scene: a speed ratio between engines doing different things
means nothing.

Usage: python bench/vs_mujoco.py [--steps N] [--repeats R] [--json]
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import time
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
from mujoco import rollout

import prehensa

H = 1e-3
MU = 0.6

#: The largest behaviour difference for which a time ratio is printed: hand-free, the two largest
#: joint tracking errors within 0.05 rad of each other; the grasps, both engines holding the
#: cylinder with a drift in the palm below 5 mm.
BEHAVIOUR_BOUNDS = {"joint_error_difference_rad": 0.05, "drift_m": 5e-3}

#: MuJoCo's solver settings in the two runs.
MUJOCO_SETTINGS = {"default": {}, "matched": {"solver": "PGS", "iterations": "200", "tolerance": "1e-6"},
                   "matched_flex": {"solver": "CG", "iterations": "200", "tolerance": "1e-6"}}

#: The MuJoCo pads' density (soft tissue, docs/hand-model.md) and their elasticity damping
#: (MuJoCo's stiffness-proportional coefficient, in s): Prehensa's pads are quasi-static, so the
#: flexes get just enough damping not to ring.
PAD_DENSITY = 1100.0
PAD_DAMPING = 0.002


def rotation_rpy(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def pose(rotation: np.ndarray, translation) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = rotation
    m[:3, 3] = translation
    return m


def quat(rotation: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, rotation.flatten())
    return q


def pad_flexes(root: ET.Element, hand: prehensa.Hand) -> None:
    """Each pad of `hand` as a volumetric MuJoCo flex in its phalanx's body: the same tetrahedra
    (nodes in the link frame), the nodes Prehensa fixes to the bone pinned to the body, the same
    Young's modulus and Poisson ratio (linear elasticity), soft-tissue density. Contact bits keep
    the flexes off the hand's capsules and off each other (Prehensa's pads touch the other
    articulations' shapes; pad against pad does not arise in this grasp), on the object."""
    bodies = {b.get("name"): b for b in root.iter("body")}
    for pad in hand.pads():
        mesh = pad["mesh"]
        flex = ET.SubElement(bodies[pad["link"]], "flexcomp", name=pad["name"], type="direct", dim="3",
                             mass=str(PAD_DENSITY * mesh.volume), radius="0.0002",
                             point=" ".join(f"{x:.9g}" for x in mesh.nodes.ravel()),
                             element=" ".join(str(i) for i in mesh.tets.ravel()))
        ET.SubElement(flex, "pin", id=" ".join(str(i) for i in pad["fixed"]))
        ET.SubElement(flex, "elasticity", young=str(pad["young"]), poisson=str(pad["poisson"]), damping=str(PAD_DAMPING))
        ET.SubElement(flex, "contact", contype="2", conaffinity="4", condim="3", friction=f"{MU} 0.005 0.0001",
                      solref="0.004 1", selfcollide="none")


def mujoco_model(hand: prehensa.Hand, palm: np.ndarray, extra: str = "", settings: str = "default", flexes: bool = False) -> mujoco.MjModel:
    """The hand's MJCF with a free palm welded to a mocap target and PD position actuators; with
    `flexes`, the pads as flexes (`pad_flexes`) and MuJoCo's `discrete` integrator, the one that
    integrates flex elasticity implicitly (MuJoCo 4 refuses it under `implicitfast`)."""
    gains = hand.coupling_gains(H)
    root = ET.fromstring(hand.to_mjcf())
    option = root.find("option")
    # MuJoCo's discrete integrator refuses PGS with flexes: the matched budget there is CG's.
    for key, value in MUJOCO_SETTINGS["matched_flex" if flexes and settings == "matched" else settings].items():
        option.set(key, value)
    option.set("timestep", str(H))
    option.set("cone", "elliptic")
    option.set("integrator", "discrete" if flexes else "implicitfast")
    if flexes:
        pad_flexes(root, hand)
        # MuJoCo's effective-metric solve fails on some steps of this scene (its warning
        # "flex stiffness is too ill-conditioned"); auto-reset would then silently restart the
        # scene, so it is off and the failures are counted instead (`mujoco_failed_solves`).
        ET.SubElement(option, "flag", autoreset="disable")
    world = root.find("worldbody")
    body = world.find("body")
    body.set("pos", " ".join(map(str, palm[:3, 3])))
    body.set("quat", " ".join(map(str, quat(palm[:3, :3]))))
    body.insert(0, ET.Element("freejoint", name="palm_free"))
    for geom in root.iter("geom"):
        geom.set("friction", f"{MU} 0.005 0.0001")
        geom.set("solref", "0.004 1")
    names = hand.joint_names
    for joint in root.iter("joint"):
        if joint.get("name") in names:
            joint.set("damping", str(0.05 * gains["joint_damping"][names.index(joint.get("name"))]))
    target = ET.SubElement(world, "body", name="palm_target", mocap="true", pos=body.get("pos"), quat=body.get("quat"))
    target.append(ET.Element("site", name="palm_target_site", size="0.001"))
    omega0 = 2 * math.pi / H / 20
    equality = ET.SubElement(root, "equality")
    ET.SubElement(equality, "weld", body1="palm", body2="palm_target", solref=f"{1 / omega0} 1")
    actuator = ET.SubElement(root, "actuator")
    for j, name in enumerate(names):
        ET.SubElement(actuator, "position", name=f"{name}_pd", joint=name, kp=str(gains["joint_stiffness"][j]), kv=str(gains["joint_damping"][j]))
    if extra:
        for element in ET.fromstring(f"<worldbody>{extra}</worldbody>"):
            world.append(element)
    return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))


def hand_free_targets(hand: prehensa.Hand, k: int, palm0: np.ndarray):
    t = k * H
    w = 2 * math.pi * 2.0
    offset = np.array([0.05 * math.sin(w * t), 0.05 * math.cos(w * t), 0.02 * math.sin(2 * w * t)])
    palm = pose(rotation_rpy(0.5 * math.sin(w * t), 0.3 * math.cos(w * t), 0.0), palm0[:3, 3] + offset)
    s = 0.175 - 0.175 * math.cos(w * t)
    limits = hand.joint_limits
    rest = np.clip(0.0, limits[:, 0], limits[:, 1])
    return palm, rest + s * (limits[:, 1] - rest)


def timed(fn, steps: int, warmup: int) -> np.ndarray:
    times = []
    for k in range(warmup + steps):
        t0 = time.perf_counter()
        fn(k)
        if k >= warmup:
            times.append(time.perf_counter() - t0)
    return np.asarray(times)


def mujoco_state(m: mujoco.MjModel, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """d's full physics state and its solver warm start (what a rollout starts from: without
    the warm start MuJoCo's first step is a cold solve, which its flex scene cannot converge)."""
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state, spec)
    return state, d.qacc_warmstart.copy()


def mujoco_rollout(m: mujoco.MjModel, d: mujoco.MjData, start: tuple[np.ndarray, np.ndarray], controls: np.ndarray) -> tuple[float, np.ndarray]:
    """`controls` (n × (nu + 3 + 4): ctrl, mocap position, mocap quaternion) rolled out from
    `start` (`mujoco_state`) in MuJoCo's C loop, one thread; returns seconds per step and the
    states (n × nstate, time first, then qpos)."""
    control_spec = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT
    assert controls.shape[1] == mujoco.mj_stateSize(m, control_spec)
    state, warmstart = start
    t0 = time.perf_counter()
    states, _ = rollout.rollout(m, d, state[None], controls[None], control_spec=control_spec, initial_warmstart=warmstart[None])
    return (time.perf_counter() - t0) / len(controls), states[0]


def mujoco_loop(m: mujoco.MjModel, d: mujoco.MjData, steps: int) -> tuple[float, mujoco.MjData]:
    """`steps` mj_step calls on a copy of `d` (its controls held); seconds per step and the copy."""
    run = copy.copy(d)
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, run)
    return (time.perf_counter() - t0) / steps, run


def mujoco_controls(m: mujoco.MjModel, joints: np.ndarray, palms: np.ndarray) -> np.ndarray:
    return np.concatenate([joints, palms[:, :3, 3], np.array([quat(p[:3, :3]) for p in palms])], axis=1)


def ratios(entry: dict, agrees: bool, why: str) -> dict:
    """The ratios of a scene, or none with the reason when the behaviours differ."""
    entry["behaviour_agrees"] = agrees
    if agrees:
        entry["engine_ratio"] = entry["prehensa_engine_median_s"] / entry["mujoco_engine_median_s"]
        entry["engine_ratio_matched"] = entry["prehensa_engine_median_s"] / entry["mujoco_matched_engine_median_s"]
        entry["ratio"] = entry["prehensa_median_s"] / entry["mujoco_median_s"]
        entry["refused"] = None
    else:
        entry["engine_ratio"] = entry["engine_ratio_matched"] = entry["ratio"] = None
        entry["refused"] = why
    return entry


def hand_free(hand: prehensa.Hand, steps: int, warmup: int, repeats: int = 5) -> dict:
    palm0 = pose(np.eye(3), [0.0, 0.0, 1.0])
    scene = prehensa.Scene(timestep=H)
    scene.add_hand(hand, "hand", palm_pose=palm0, pads=False)
    sim = prehensa.Simulation(scene)
    engine = []
    errors_p = []

    def step_prehensa(k):
        palm, q = hand_free_targets(hand, k, palm0)
        sim.set_hand_target("hand", palm_pose=palm, joints=q)
        r = sim.step()
        engine.append(sum(t for _, t in r.stages))
        errors_p.append(np.abs(sim.hand_state("hand")["q"] - q).max())

    p_times = timed(step_prehensa, steps, warmup)
    m = mujoco_model(hand, palm0)
    d = mujoco.MjData(m)
    qadr = [m.jnt_qposadr[m.joint(n).id] for n in hand.joint_names]
    errors_m = []

    def step_mujoco(k):
        palm, q = hand_free_targets(hand, k, palm0)
        d.mocap_pos[0] = palm[:3, 3]
        d.mocap_quat[0] = quat(palm[:3, :3])
        d.ctrl[:] = q
        mujoco.mj_step(m, d)
        errors_m.append(np.abs(d.qpos[qadr] - q).max())

    m_times = timed(step_mujoco, steps, warmup)
    # Engine-only: the next `steps` steps of the same motion (whole periods of it: 0.5 s), in one
    # call per engine, alternating; each MuJoCo setting from the same state.
    first = warmup + steps
    palms, joints = zip(*(hand_free_targets(hand, first + k, palm0) for k in range(steps)))
    palms, joints = np.array(palms), np.array(joints)
    controls = mujoco_controls(m, joints, palms)
    matched = mujoco_model(hand, palm0, settings="matched")
    dm = mujoco.MjData(matched)
    dm.qpos[:], dm.qvel[:], dm.mocap_pos[:], dm.mocap_quat[:] = d.qpos, d.qvel, d.mocap_pos, d.mocap_quat
    state, state_matched = mujoco_state(m, d), mujoco_state(matched, dm)
    p_engine, m_engine, mm_engine, engine_errors = [], [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        angles, _ = sim.run("hand", steps, palms, joints)
        p_engine.append((time.perf_counter() - t0) / steps)
        engine_errors.append(float(np.abs(angles - joints).max()))
        m_engine.append(mujoco_rollout(m, d, state, controls)[0])
        mm_engine.append(mujoco_rollout(matched, dm, state_matched, controls)[0])
    entry = {
        "name": "hand-free",
        "prehensa_engine_median_s": float(np.median(p_engine)), "mujoco_engine_median_s": float(np.median(m_engine)),
        "mujoco_matched_engine_median_s": float(np.median(mm_engine)),
        "prehensa_median_s": float(np.median(p_times)), "mujoco_median_s": float(np.median(m_times)),
        "prehensa_stages_median_s": float(np.median(engine[warmup:])),
        "prehensa_max_joint_error_rad": float(np.max(errors_p[warmup:])), "mujoco_max_joint_error_rad": float(np.max(errors_m[warmup:])),
        "prehensa_engine_run_max_joint_error_rad": max(engine_errors),
    }
    difference = abs(entry["prehensa_max_joint_error_rad"] - entry["mujoco_max_joint_error_rad"])
    bound = BEHAVIOUR_BOUNDS["joint_error_difference_rad"]
    return ratios(entry, difference <= bound, f"largest joint tracking errors differ by {difference:.3f} rad (bound {bound} rad)")


def grasp_layout(hand: prehensa.Hand) -> dict:
    """The power grasp's geometry, as `prehensa_hand::experiments::power_grasp` lays it out."""
    palm = pose(np.eye(3), [0.0, 0.0, 0.3])
    length, width, thickness = hand.palm_size
    lowest = min([-0.5 * thickness] + [p["mesh"].nodes[:, 2].min() for p in hand.pads() if p["link"] == "palm"])
    radius, cyl_length = 0.02, 0.16
    centre = np.array([0.25 * length, 0.0, 0.3 + lowest - 0.0005 - radius])
    boxes = []
    support, stop = np.array([0.08, 0.015, 0.02]), np.array([0.01, 0.015, radius])
    for side in (1.0, -1.0):
        y = side * (0.5 * cyl_length - 0.5 * support[1])
        boxes.append((support, [centre[0], y, centre[2] - radius - 0.5 * support[2]]))
        boxes.append((stop, [centre[0] - radius - 0.5 * stop[0] - 2e-4, y, centre[2] - 0.5 * stop[2]]))
    deg = np.radians
    open_q = np.zeros(20)
    open_q[:4] = deg([0.0, -25.0, 10.0, 0.0])
    grasp_q = open_q.copy()
    for f in range(1, 5):
        grasp_q[4 * f: 4 * f + 4] = deg([0.0, 80.0, 100.0, 60.0])
    limits = hand.joint_limits
    return {"palm": palm, "centre": centre, "radius": radius, "length": cyl_length, "boxes": boxes,
            "open": np.clip(open_q, limits[:, 0], limits[:, 1]), "grasp": np.clip(grasp_q, limits[:, 0], limits[:, 1])}


def grasp_phases(k: int, g: dict):
    """Joint targets and palm target at step k: close 0.8 s, lift 0.8 s, then hold."""
    close = min(k * H / 0.6, 1.0)
    q = g["open"] + close * (g["grasp"] - g["open"])
    lift_t = max(k - 800, 0) * H / 0.5
    s = min(lift_t, 1.0)
    s = s * s * (3 - 2 * s)
    palm = g["palm"].copy()
    palm[2, 3] += 0.05 * s
    return q, palm


def grasp(hand: prehensa.Hand, steps: int, repeats: int = 5, soft: bool = False) -> dict:
    """`grasp-rigid` (bone capsules only) or, with `soft`, `grasp-soft-vs-flex` (Prehensa's FEM
    pads against the same tetrahedra as MuJoCo flexes)."""
    g = grasp_layout(hand)
    across = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # body x along world y
    scene = prehensa.Scene(timestep=H)
    scene.add_hand(hand, "hand", palm_pose=g["palm"], pads=soft)
    scene.add_body("cylinder", shape="cylinder", radius=g["radius"], length=g["length"], mass=0.3, pose=pose(across, g["centre"]))
    for i, (size, at) in enumerate(g["boxes"]):
        scene.add_fixed(f"box{i}", shape="box", size=tuple(size), pose=pose(np.eye(3), at))
    sim = prehensa.Simulation(scene)
    sim.place_hand("hand", g["open"])
    prep = 1600 + 300
    for k in range(prep):
        q, palm = grasp_phases(k, g)
        sim.set_hand_target("hand", palm_pose=palm, joints=q)
        sim.step()
    engine, start, drift_p, pen_p, contacts_p = [], None, 0.0, 0.0, 0

    def in_palm_p():
        palm = sim.hand_state("hand")["palm_pose"]
        cyl = sim.body_state("cylinder")["pose"][:3, 3]
        return np.linalg.solve(palm, np.append(cyl, 1.0))[:3]

    start = in_palm_p()

    def step_prehensa(k):
        nonlocal drift_p, pen_p, contacts_p
        r = sim.step()
        engine.append(sum(t for _, t in r.stages))
        drift_p = max(drift_p, float(np.linalg.norm(in_palm_p() - start)))
        c = r.contacts
        # The cylinder's own pressing contacts only.
        on_cylinder = np.char.startswith(c["body_a"], "cylinder/") | np.char.startswith(c["body_b"], "cylinder/")
        pen_p = max([pen_p, *(-c["gap"][(c["force"] > 0) & on_cylinder])])
        contacts_p = int(np.count_nonzero((c["force"] > 0) & on_cylinder))

    p_times = timed(step_prehensa, steps, 0)
    lifted_p = sim.body_state("cylinder")["pose"][2, 3] > g["centre"][2] + 0.025
    axial = 0.5 * 0.3 * g["radius"] ** 2
    across_i = 0.3 * (3 * g["radius"] ** 2 + g["length"] ** 2) / 12
    # With flexes, the object and supports collide with everything (contact bits 7), the hand's
    # capsules (1) and the flexes (2, affinity 4) not with each other.
    bits = ' contype="7" conaffinity="7"' if soft else ""
    extra = (f'<body name="cylinder" pos="{g["centre"][0]} {g["centre"][1]} {g["centre"][2]}" quat="{" ".join(map(str, quat(across)))}">'
             f'<freejoint/><inertial pos="0 0 0" mass="0.3" diaginertia="{axial} {across_i} {across_i}"/>'
             f'<geom type="cylinder" size="{g["radius"]} {0.5 * g["length"]}" quat="0.7071068 0 0.7071068 0" friction="{MU} 0.005 0.0001" solref="0.004 1"{bits}/></body>')
    for i, (size, at) in enumerate(g["boxes"]):
        extra += f'<geom name="box{i}" type="box" size="{size[0] / 2} {size[1] / 2} {size[2] / 2}" pos="{at[0]} {at[1]} {at[2]}" friction="{MU} 0.005 0.0001"{bits}/>'
    def prepared(settings: str):
        m = mujoco_model(hand, g["palm"], extra, settings, flexes=soft)
        d = mujoco.MjData(m)
        d.qpos[[m.jnt_qposadr[m.joint(n).id] for n in hand.joint_names]] = g["open"]
        for k in range(prep):
            q, palm = grasp_phases(k, g)
            d.ctrl[:] = q
            d.mocap_pos[0] = palm[:3, 3]
            mujoco.mj_step(m, d)
        return m, d

    m, d = prepared("default")
    cyl_body = m.body("cylinder").id
    cyl_geom = int(np.flatnonzero(m.geom_bodyid == cyl_body)[0])
    palm_body = m.body("palm").id

    def in_palm_m():
        r = d.xmat[palm_body].reshape(3, 3)
        return r.T @ (d.xpos[cyl_body] - d.xpos[palm_body])

    start_m = in_palm_m()
    drift_m, pen_m, contacts_m = 0.0, 0.0, 0

    def step_mujoco(k):
        nonlocal drift_m, pen_m, contacts_m
        mujoco.mj_step(m, d)
        drift_m = max(drift_m, float(np.linalg.norm(in_palm_m() - start_m)))
        # The cylinder's own pairs only (the hand's pairs are excluded in the MJCF anyway; a flex
        # contact has geom -1 on its flex side).
        contacts_m = 0
        for c in d.contact[: d.ncon]:
            if cyl_geom in (c.geom1, c.geom2):
                pen_m = max(pen_m, float(-c.dist))
                contacts_m += 1

    m_times = timed(step_mujoco, steps, 0)
    lifted_m = d.xpos[cyl_body][2] > g["centre"][2] + 0.025
    # Engine-only: the hold goes on, targets fixed, N steps per call, alternating.
    matched, dm = prepared("matched")
    q_hold, palm_hold = grasp_phases(prep, g)
    controls = mujoco_controls(m, np.tile(q_hold, (steps, 1)), np.tile(palm_hold, (steps, 1, 1)))
    state, state_matched = mujoco_state(m, d), mujoco_state(matched, dm)
    p_engine, m_engine, mm_engine, m_engine_held, failed_solves = [], [], [], [], 0
    cyl_z = 1 + m.jnt_qposadr[m.body_jntadr[cyl_body]] + 2  # in a rollout state: time, then qpos
    for _ in range(repeats):
        t0 = time.perf_counter()
        sim.run("hand", steps)
        p_engine.append((time.perf_counter() - t0) / steps)
        for model, data, start_state, times in ((m, d, state, m_engine), (matched, dm, state_matched, mm_engine)):
            if soft:
                # MuJoCo's rollout of the flex scene fails its first solve from a saved state
                # (the warm start it restores is not enough for the effective-metric solve) and
                # then times something else; a plain mj_step loop on a copy of the data does
                # the hold, and at tens of milliseconds a step the loop's Python costs nothing.
                seconds, final = mujoco_loop(model, data, steps)
                end_time, end_z = final.time, final.qpos[cyl_z - 1]
                failed_solves += final.warning[mujoco.mjtWarning.mjWARN_BADQACC].number - data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
            else:
                seconds, states = mujoco_rollout(model, data, start_state, controls)
                end_time, end_z = states[-1, 0], states[-1, cyl_z]
            times.append(seconds)
            # A run that reset itself (MuJoCo's auto-reset on a bad acceleration) or dropped the
            # cylinder is not timing the hold.
            m_engine_held.append(bool(abs(end_time - start_state[0][0] - steps * H) < 0.5 * H and end_z > g["centre"][2] + 0.025))
    lifted_engine = sim.body_state("cylinder")["pose"][2, 3] > g["centre"][2] + 0.025
    entry = {
        "name": "grasp-soft-vs-flex" if soft else "grasp-rigid",
        "prehensa_engine_median_s": float(np.median(p_engine)), "mujoco_engine_median_s": float(np.median(m_engine)),
        "mujoco_matched_engine_median_s": float(np.median(mm_engine)),
        "prehensa_median_s": float(np.median(p_times)), "mujoco_median_s": float(np.median(m_times)),
        "prehensa_stages_median_s": float(np.median(engine)),
        "prehensa_held": bool(lifted_p and lifted_engine), "mujoco_held": bool(lifted_m and all(m_engine_held)),
        "prehensa_drift_m": drift_p, "mujoco_drift_m": drift_m,
        "prehensa_max_penetration_m": pen_p, "mujoco_max_penetration_m": pen_m,
        "prehensa_contacts": contacts_p, "mujoco_contacts": contacts_m,
        "mujoco_failed_solves": int(failed_solves + sum(x.warning[mujoco.mjtWarning.mjWARN_BADQACC].number for x in (d, dm))),
    }
    bound = BEHAVIOUR_BOUNDS["drift_m"]
    agrees = entry["prehensa_held"] and entry["mujoco_held"] and max(drift_p, drift_m) < bound
    return ratios(entry, agrees, f"held {entry['prehensa_held']} / {entry['mujoco_held']}, drift {drift_p:.2e} / {drift_m:.2e} m (bound {bound} m)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="timed steps per run (whole periods of hand-free's 0.5 s motion)")
    parser.add_argument("--repeats", type=int, default=5, help="engine-only runs per engine, alternating")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    hand = prehensa.Hand.default("right")
    scenes = [hand_free(hand, args.steps, 500, args.repeats), grasp(hand, args.steps, args.repeats),
              grasp(hand, args.steps, args.repeats, soft=True)]
    if args.json:
        print(json.dumps({"scenes": scenes, "mujoco_version": mujoco.__version__, "mujoco_settings": MUJOCO_SETTINGS, "behaviour_bounds": BEHAVIOUR_BOUNDS}, indent=2))
        return
    print(f"Prehensa vs MuJoCo {mujoco.__version__}, {args.steps} steps at 1 ms; engine-only: N steps per call, median of {args.repeats} alternating runs")
    for s in scenes:
        us = lambda k: s[k] * 1e6  # noqa: E731
        print(f"{s['name']:<12} engine: prehensa {us('prehensa_engine_median_s'):7.1f} µs, mujoco {us('mujoco_engine_median_s'):7.1f} µs "
              f"(matched budget {us('mujoco_matched_engine_median_s'):7.1f} µs); Python-level: {us('prehensa_median_s'):7.1f} vs {us('mujoco_median_s'):7.1f} µs")
        if s["refused"]:
            print(f"             no ratio: the engines do not do the same thing ({s['refused']})")
        else:
            print(f"             ratios: engine {s['engine_ratio']:.2f} (matched {s['engine_ratio_matched']:.2f}), Python-level {s['ratio']:.2f}")
        skip = ("name", "refused", "behaviour_agrees", "engine_ratio", "engine_ratio_matched", "ratio")
        rest = {k: v for k, v in s.items() if not k.endswith("median_s") and k not in skip}
        print("             " + ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}" for k, v in rest.items()))


if __name__ == "__main__":
    main()
