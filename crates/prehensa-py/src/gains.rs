//! `prehensa.gain_table` and `prehensa.stability`: the couplings' gains and their stability.

use crate::convert::value_error;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use prehensa_hand::gains;
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyDict};

/// Table III.4: rows (ω0, k, b, 2√(km)) over ω0 = ωe/20 … ωe/10, from a period (s) or ωe (rad/s).
#[pyfunction]
#[pyo3(signature = (period = None, mass = 1.0, xi = 1.0, sampling_pulsation = None))]
pub(crate) fn gain_table<'py>(
    py: Python<'py>,
    period: Option<f64>,
    mass: f64,
    xi: f64,
    sampling_pulsation: Option<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let omega_e = match (period, sampling_pulsation) {
        (Some(t), None) if t > 0.0 => 2.0 * std::f64::consts::PI / t,
        (None, Some(w)) if w > 0.0 => w,
        _ => return Err(value_error("give a positive period (s) or sampling_pulsation (rad/s), not both")),
    };
    let rows = gains::gain_table(omega_e, mass, xi);
    Ok(Array2::from_shape_fn((rows.len(), 4), |(r, c)| [rows[r].omega0, rows[r].stiffness, rows[r].damping, rows[r].critical_damping][c]).into_pyarray(py))
}

/// Stability of m ẍ + b ẋ + k x = 0 under `scheme` ('explicit', 'central', 'implicit') with step
/// `period`: dict with continuous_stable, overshoot_free, damping_ratio, discrete_stable, poles
/// (2 complex), spectral_radius, characteristic.
#[pyfunction]
#[pyo3(signature = (mass, stiffness, damping, period, scheme = "implicit"))]
pub(crate) fn stability<'py>(py: Python<'py>, mass: f64, stiffness: f64, damping: f64, period: f64, scheme: &str) -> PyResult<Bound<'py, PyDict>> {
    let scheme_kind = gains::Scheme::parse(scheme).ok_or_else(|| value_error(format!("scheme: expected explicit, central or implicit, got '{scheme}'")))?;
    if !(mass > 0.0 && stiffness > 0.0 && damping >= 0.0 && period > 0.0) {
        return Err(value_error("mass, stiffness and period must be positive, damping non-negative"));
    }
    let r = gains::analyse(mass, stiffness, damping, period, scheme_kind);
    let out = PyDict::new(py);
    out.set_item("continuous_stable", r.continuous_stable)?;
    out.set_item("overshoot_free", r.overshoot_free)?;
    out.set_item("damping_ratio", r.damping_ratio)?;
    out.set_item("discrete_stable", r.discrete_stable)?;
    let poles: Vec<Bound<'py, PyComplex>> = r.poles.iter().map(|p| PyComplex::from_doubles(py, p.re, p.im)).collect();
    out.set_item("poles", poles)?;
    out.set_item("spectral_radius", r.spectral_radius)?;
    out.set_item("characteristic", r.characteristic.to_vec())?;
    Ok(out)
}
