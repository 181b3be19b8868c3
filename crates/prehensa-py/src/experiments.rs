//! `prehensa.experiments`: the virtual experiments (indentation, sphere on a plane, pad
//! compression and calibration, incline, pinch, power grasp, finger flexion).

use crate::convert::{float_array, value_error};
use crate::fem::{fem_error, parse_formulation, PyTetMesh};
use crate::hand::PyHand;
use numpy::PyArray1;
use prehensa_hand::experiments::finger_flexion::finger_flexion as hand_finger_flexion;
use prehensa_hand::experiments::pinch::Pinch;
use prehensa_hand::experiments::power_grasp::PowerGrasp;
use prehensa_hand::pads::pad_compression as hand_pad_compression;
use prehensa_hand::{Finger, Hand, Side};
use prehensa_sim::experiments::incline::Incline;
use prehensa_sim::fem::experiments::{indent as fem_indent, sphere_on_plane as fem_sphere_on_plane, BallMesh, IndenterShape};
use prehensa_sim::fem::indentation::IndentationPoint;
use prehensa_sim::fem::Material;
use prehensa_sim::friction::FrictionCoefficients;
use pyo3::prelude::*;
use pyo3::types::PyDict;

pub(crate) fn curve_dict<'py>(py: Python<'py>, curve: &[IndentationPoint]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("depth", PyArray1::from_vec(py, curve.iter().map(|p| p.depth).collect()))?;
    d.set_item("force", PyArray1::from_vec(py, curve.iter().map(|p| p.force).collect()))?;
    d.set_item("contact_area", PyArray1::from_vec(py, curve.iter().map(|p| p.contact_area).collect()))?;
    d.set_item("contact_nodes", PyArray1::from_vec(py, curve.iter().map(|p| p.contact_nodes as i64).collect()))?;
    d.set_item("residual", PyArray1::from_vec(py, curve.iter().map(|p| p.residual).collect()))?;
    Ok(d)
}

/// A rigid plate or ball pressed down onto the top of a mesh whose base is held, frictionless,
/// quasi-static: dict of depth (m), force (N), contact_area (m²), contact_nodes, residual.
#[pyfunction]
#[pyo3(signature = (mesh, young, poisson, indenter = "plate", radius = None, depths = None, formulation = "p1"))]
#[allow(clippy::too_many_arguments)] // Python's keyword arguments, one each
pub(crate) fn indent<'py>(
    py: Python<'py>,
    mesh: &PyTetMesh,
    young: f64,
    poisson: f64,
    indenter: &str,
    radius: Option<f64>,
    depths: Option<&Bound<'py, PyAny>>,
    formulation: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let material = Material::new(young, poisson).map_err(fem_error)?;
    let shape = match (indenter, radius) {
        ("plate", None) => IndenterShape::Plate,
        ("sphere", Some(r)) => IndenterShape::Sphere(r),
        _ => return Err(value_error("indenter: 'plate' (no radius) or 'sphere' with a radius in m")),
    };
    let depths = match depths {
        Some(d) => {
            let n: usize = d.py().import("numpy")?.call_method1("size", (d,))?.extract()?;
            float_array(d, &[n], "depths")?
        }
        None => return Err(value_error("depths: give the indentation depths in m")),
    };
    let curve = fem_indent(&mesh.mesh, &material, parse_formulation(formulation)?, shape, &depths).map_err(fem_error)?;
    curve_dict(py, &curve)
}

/// The thesis's elastic sphere pressed onto a rigid plane (Fig. IV.109): dict of depth, force,
/// contact_area, contact_nodes, residual, plus weight (N), weight_depth (m or None), nodes, tets.
/// `nodes` (with `seed`) meshes an unstructured ball instead of the structured one.
#[pyfunction]
#[pyo3(signature = (radius = 0.01, resolution = 6, young = 1e7, poisson = 0.49, formulation = "anp", density = 1100.0, depths = None, nodes = None, seed = 0))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn sphere_on_plane<'py>(
    py: Python<'py>,
    radius: f64,
    resolution: usize,
    young: f64,
    poisson: f64,
    formulation: &str,
    density: f64,
    depths: Option<&Bound<'py, PyAny>>,
    nodes: Option<usize>,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let material = Material::new(young, poisson).map_err(fem_error)?;
    let depths = match depths {
        Some(d) => {
            let n: usize = d.py().import("numpy")?.call_method1("size", (d,))?.extract()?;
            float_array(d, &[n], "depths")?
        }
        None => (0..=10).map(|k| k as f64 * 0.05 * radius / 10.0).collect(),
    };
    let ball = match nodes {
        Some(nodes) => BallMesh::Unstructured { nodes, seed },
        None => BallMesh::Structured(resolution),
    };
    let r = fem_sphere_on_plane(radius, ball, &material, parse_formulation(formulation)?, density, &depths).map_err(fem_error)?;
    let d = curve_dict(py, &r.curve)?;
    d.set_item("weight", r.weight)?;
    d.set_item("weight_depth", r.weight_depth)?;
    d.set_item("nodes", r.nodes)?;
    d.set_item("tets", r.tets)?;
    Ok(d)
}

/// A rigid flat plate pressed onto a hand's pad from the palmar side (tilted by `plate_angle`
/// radians towards the fingertip): dict of depth, force, contact_area, contact_nodes, residual.
#[pyfunction]
#[pyo3(signature = (hand, finger, pad, depths, plate_angle = 0.0))]
pub(crate) fn pad_compression<'py>(
    py: Python<'py>,
    hand: &PyHand,
    finger: &str,
    pad: &str,
    depths: &Bound<'py, PyAny>,
    plate_angle: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let finger = Finger::parse(finger).ok_or_else(|| value_error(format!("finger: expected thumb, index, middle, ring or little, got '{finger}'")))?;
    let n: usize = py.import("numpy")?.call_method1("size", (depths,))?.extract()?;
    let depths = float_array(depths, &[n], "depths")?;
    let curve = hand_pad_compression(&hand.hand, finger, pad, &depths, plate_angle).map_err(value_error)?;
    curve_dict(py, &curve)
}

/// Fits a pad's Young's modulus to measured `depths` (m) and `forces` (N) of a flat plate pressed
/// on it: dict with young (Pa), predicted_force (N), rms_log_error, max_relative_error.
#[pyfunction]
#[pyo3(signature = (hand, finger, pad, depths, forces, plate_angle = 0.0))]
pub(crate) fn calibrate_pad<'py>(
    py: Python<'py>,
    hand: &PyHand,
    finger: &str,
    pad: &str,
    depths: &Bound<'py, PyAny>,
    forces: &Bound<'py, PyAny>,
    plate_angle: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let finger = Finger::parse(finger).ok_or_else(|| value_error(format!("finger: expected thumb, index, middle, ring or little, got '{finger}'")))?;
    let n: usize = py.import("numpy")?.call_method1("size", (depths,))?.extract()?;
    let depths = float_array(depths, &[n], "depths")?;
    let forces = float_array(forces, &[n], "forces")?;
    let fit = prehensa_hand::pads::calibrate_pad(&hand.hand, finger, pad, &depths, &forces, plate_angle).map_err(value_error)?;
    let out = PyDict::new(py);
    out.set_item("young", fit.young)?;
    out.set_item("predicted_force", PyArray1::from_slice(py, &fit.predicted))?;
    out.set_item("rms_log_error", fit.rms_log_error)?;
    out.set_item("max_relative_error", fit.max_relative_error)?;
    Ok(out)
}

/// The given hand, or the default right hand.
pub(crate) fn hand_or_default(hand: Option<&PyHand>) -> std::borrow::Cow<'_, Hand> {
    match hand {
        Some(h) => std::borrow::Cow::Borrowed(&h.hand),
        None => std::borrow::Cow::Owned(Hand::default_hand(Side::Right)),
    }
}

/// A block released at rest on a plane tilted by `angle` radians: dict with sliding, acceleration
/// (fitted, m/s² down the slope), expected_acceleration (closed form), displacement (m),
/// max_penetration (m), converged, time and position (arrays).
#[pyfunction]
#[pyo3(signature = (angle, mu, mass = 1.0, duration = 1.0, mu_dynamic = None, timestep = 1e-3))]
pub(crate) fn incline<'py>(
    py: Python<'py>,
    angle: f64,
    mu: f64,
    mass: f64,
    duration: f64,
    mu_dynamic: Option<f64>,
    timestep: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let friction = FrictionCoefficients { static_mu: mu, dynamic_mu: mu_dynamic.unwrap_or(mu) };
    let r = Incline { angle, friction, mass, duration, timestep }.run().map_err(value_error)?;
    let out = PyDict::new(py);
    out.set_item("sliding", r.sliding)?;
    out.set_item("acceleration", r.acceleration)?;
    out.set_item("expected_acceleration", r.expected_acceleration)?;
    out.set_item("displacement", r.displacement)?;
    out.set_item("max_penetration", r.max_penetration)?;
    out.set_item("converged", r.converged)?;
    out.set_item("time", PyArray1::from_slice(py, &r.time))?;
    out.set_item("position", PyArray1::from_slice(py, &r.position))?;
    Ok(out)
}

/// Two index pulps of `hand` (the default right hand if None) squeeze an upright cylinder of
/// `mass` kg with `grip_force` N each: dict with held, slip (m), final_speed (m/s), threshold_mu,
/// mean_contacts, unconverged_steps, time and slip_history (arrays).
#[pyfunction]
#[pyo3(signature = (mu, grip_force, mass, duration = 2.0, hand = None))]
pub(crate) fn pinch<'py>(py: Python<'py>, mu: f64, grip_force: f64, mass: f64, duration: f64, hand: Option<&PyHand>) -> PyResult<Bound<'py, PyDict>> {
    let hand = hand_or_default(hand);
    let r = Pinch { mu, grip_force, mass, duration, ..Default::default() }.run(&hand).map_err(value_error)?;
    let out = PyDict::new(py);
    out.set_item("held", r.held)?;
    out.set_item("slip", r.slip)?;
    out.set_item("final_speed", r.final_speed)?;
    out.set_item("threshold_mu", r.threshold_mu)?;
    out.set_item("mean_contacts", r.mean_contacts)?;
    out.set_item("unconverged_steps", r.unconverged_steps)?;
    out.set_item("time", PyArray1::from_slice(py, &r.time))?;
    out.set_item("slip_history", PyArray1::from_slice(py, &r.slip_history))?;
    Ok(out)
}

/// The padded hand (`hand`, default right) closes on a cylinder of `mass` kg, lifts it, holds it
/// `duration` s and opens: dict with held, drift (m), max_penetration (m), mean_contacts,
/// dropped, drop (m), unconverged_steps, median_step_s, grip_force (N), force_jitter (N).
#[pyfunction]
#[pyo3(signature = (mass = 0.3, mu = None, duration = 10.0, hand = None, pads = true))]
pub(crate) fn power_grasp<'py>(py: Python<'py>, mass: f64, mu: Option<f64>, duration: f64, hand: Option<&PyHand>, pads: bool) -> PyResult<Bound<'py, PyDict>> {
    let hand = hand_or_default(hand);
    let r = PowerGrasp { mass, mu: mu.map(|m| (m, m)), duration, pads, ..Default::default() }.run(&hand).map_err(value_error)?;
    let out = PyDict::new(py);
    out.set_item("held", r.held)?;
    out.set_item("drift", r.drift)?;
    out.set_item("max_penetration", r.max_penetration)?;
    out.set_item("mean_contacts", r.mean_contacts)?;
    out.set_item("dropped", r.dropped)?;
    out.set_item("drop", r.drop)?;
    out.set_item("unconverged_steps", r.unconverged_steps)?;
    out.set_item("median_step_s", r.median_step_s)?;
    out.set_item("grip_force", r.grip_force)?;
    out.set_item("force_jitter", r.force_jitter)?;
    Ok(out)
}

/// One finger of `hand` (default right) closes to 95 % of its flexion limits until its pads press
/// on each other: dict with pad_contacts, pad_force (N), contacts_at_rest, angles and targets
/// ((3,) MCP, PIP, DIP, rad), max_deformation (m), unconverged_steps, fallbacks.
#[pyfunction]
#[pyo3(signature = (finger = "index", duration = 1.0, hand = None))]
pub(crate) fn finger_flexion<'py>(py: Python<'py>, finger: &str, duration: f64, hand: Option<&PyHand>) -> PyResult<Bound<'py, PyDict>> {
    let f = Finger::parse(finger).ok_or_else(|| value_error(format!("finger: expected index, middle, ring or little, got '{finger}'")))?;
    let hand = hand_or_default(hand);
    let r = hand_finger_flexion(&hand, f, duration).map_err(value_error)?;
    let out = PyDict::new(py);
    out.set_item("pad_contacts", r.pad_contacts)?;
    out.set_item("pad_force", r.pad_force)?;
    out.set_item("contacts_at_rest", r.contacts_at_rest)?;
    out.set_item("angles", PyArray1::from_slice(py, &r.angles))?;
    out.set_item("targets", PyArray1::from_slice(py, &r.targets))?;
    out.set_item("max_deformation", r.max_deformation)?;
    out.set_item("unconverged_steps", r.unconverged_steps)?;
    out.set_item("fallbacks", r.fallbacks)?;
    Ok(out)
}
