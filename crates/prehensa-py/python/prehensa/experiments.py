"""Virtual experiments, each returning a dict of numpy arrays (SI units).

- ``indent``: a rigid plate or ball pressed onto the top of any mesh whose base is held
  (a virtual material-testing indenter), frictionless and quasi-static, solved on the same
  condensed surface compliance the contact solver uses.
- ``sphere_on_plane``: the thesis's elastic sphere pressed onto a rigid plane (Fig. IV.109).
- ``pad_compression``: a rigid flat plate pressed onto one of a hand's pads.
- ``incline``: a block on a tilted plane (friction angle, sliding acceleration).
- ``pinch``: two fingertip pulps squeezing an upright cylinder (threshold ``μ = m g / 2F``).
- ``power_grasp``: the padded hand closing on a cylinder, lifting, holding and releasing it.
- ``finger_flexion``: one finger closing until its own pads press on each other.
"""

from __future__ import annotations

from typing import Literal, Optional

import numpy as np
import numpy.typing as npt

from prehensa import _native
from prehensa.fem import TetMesh


def indent(mesh: TetMesh, E: float, nu: float, indenter: Literal["plate", "sphere"] = "plate",
           radius: Optional[float] = None, depths: npt.ArrayLike = (), formulation: Literal["p1", "anp"] = "p1") -> dict:
    """Force (N), contact area (m²) and contact nodes at each depth (m) past first touch."""
    return _native.indent(mesh._native, E, nu, indenter, radius, np.asarray(depths, dtype=float), formulation)


def sphere_on_plane(radius: float = 0.01, resolution: int = 6, E: float = 1e7, nu: float = 0.49,
                    formulation: Literal["p1", "anp"] = "anp", density: float = 1100.0,
                    depths: Optional[npt.ArrayLike] = None, nodes: Optional[int] = None,
                    seed: int = 0) -> dict:
    """The elastic sphere (top cap held) pressed onto a rigid plane by each imposed displacement;
    also its weight (N) and the displacement at which the contact carries it. The ball is the
    structured mesh of ``resolution`` cells across, or, with ``nodes``, an unstructured
    (Delaunay) one of that many nodes scattered by ``seed`` (180: the thesis's 180 nodes and 200
    skin triangles)."""
    d = None if depths is None else np.asarray(depths, dtype=float)
    return _native.sphere_on_plane(radius, resolution, E, nu, formulation, density, d, nodes, seed)


def pad_compression(hand, finger: str, pad: str, depths: npt.ArrayLike, plate_angle: float = 0.0) -> dict:
    """A plate pressed onto ``{finger}_{pad}_pad`` (pad: proximal, middle, distal; the thumb has
    proximal and distal) from the palmar side, tilted ``plate_angle`` radians towards the tip."""
    return _native.pad_compression(hand, finger, pad, np.asarray(depths, dtype=float), plate_angle)


def calibrate_pad(hand, finger: str, pad: str, depths: npt.ArrayLike, forces: npt.ArrayLike,
                  plate_angle: float = 0.0) -> dict:
    """Fits the pad's Young's modulus to measured ``depths`` (m) and ``forces`` (N) of a flat plate
    pressed on it (as ``pad_compression``): ``young`` (Pa; put ``young_kpa`` under ``[pads]`` in
    the model file), ``predicted_force`` (N), ``rms_log_error`` and ``max_relative_error`` (how
    far one linear modulus is from the measured curve's shape)."""
    return _native.calibrate_pad(hand, finger, pad, np.asarray(depths, dtype=float), np.asarray(forces, dtype=float), plate_angle)


def incline(angle: float, mu: float, mass: float = 1.0, duration: float = 1.0,
            mu_dynamic: Optional[float] = None) -> dict:
    """A block released at rest on a plane tilted by ``angle`` radians, static friction ``mu``
    (dynamic ``mu_dynamic``, default ``mu``): ``sliding`` (bool), ``acceleration`` (m/s² down the
    slope, fitted), ``expected_acceleration`` (``g (sin θ − μ cos θ)`` or 0), ``displacement`` (m),
    ``max_penetration`` (m), ``time`` and ``position`` arrays."""
    return _native.incline(angle, mu, mass, duration, mu_dynamic)


def pinch(mu: float, grip_force: float, mass: float, duration: float = 2.0, hand=None) -> dict:
    """Two index pulps of ``hand`` (default right hand) squeeze an upright cylinder of ``mass`` kg
    with ``grip_force`` N each; after its support is withdrawn: ``held`` (bool), ``slip`` (m,
    relative to the fingers), ``final_speed`` (m/s), ``threshold_mu`` (``m g / 2F``),
    ``mean_contacts``, ``time`` and ``slip_history`` arrays."""
    return _native.pinch(mu, grip_force, mass, duration, hand)


def power_grasp(mass: float = 0.3, mu: Optional[float] = None, duration: float = 10.0, hand=None,
                pads: bool = True) -> dict:
    """The padded hand (default right) closes on a cylinder of ``mass`` kg (friction ``mu``,
    default the bundled skin–steel values), lifts it 5 cm, holds it ``duration`` s and opens:
    ``held``, ``drift`` (m, in the palm frame), ``max_penetration`` (m), ``mean_contacts``,
    ``dropped``, ``grip_force`` (N), ``force_jitter`` (N), ``median_step_s``."""
    return _native.power_grasp(mass, mu, duration, hand, pads)


def finger_flexion(finger: str = "index", duration: float = 1.0, hand=None) -> dict:
    """``finger`` of ``hand`` (default right) closes over ``duration`` s to 95 % of its flexion
    limits: ``pad_contacts`` and ``pad_force`` (N) between its pads (and the palm's) at the end,
    ``contacts_at_rest``, ``angles`` and ``targets`` (MCP, PIP, DIP, rad), ``max_deformation`` (m)."""
    return _native.finger_flexion(finger, duration, hand)
