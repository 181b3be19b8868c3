//! The safety distances of ISO 13855 and ISO 13857 (`prehensa.safety`).

use prehensa_press::standards::{iso13855 as minimum_distance, iso13857 as reach_through, Approach, Device, Opening};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// ISO 13855's minimum distance: (S m, K m/s, C m, rule, steps).
#[pyfunction]
#[pyo3(name = "_iso13855")]
#[allow(clippy::too_many_arguments)]
pub fn iso13855(
    device: &str,
    time: f64,
    resolution: Option<f64>,
    beams: usize,
    approach: &str,
    height: Option<f64>,
    closing_speed: f64,
) -> PyResult<(f64, f64, f64, String, Vec<String>)> {
    let device = match device {
        "light-curtain" => Device::LightCurtain {
            resolution: resolution.ok_or_else(|| PyValueError::new_err("resolution: a light curtain needs its detection capability (m)"))?,
        },
        "multi-beam" => Device::MultiBeam { beams },
        "single-beam" => Device::SingleBeam,
        "two-hand" => Device::TwoHand,
        "laser-aopd" => Device::LaserAopd { closing_speed },
        other => return Err(PyValueError::new_err(format!("device: expected light-curtain, multi-beam, single-beam, two-hand or laser-aopd, got {other:?}"))),
    };
    let approach = match approach {
        "normal" => Approach::Normal,
        "parallel" => Approach::Parallel,
        other => return Err(PyValueError::new_err(format!("approach: expected normal or parallel, got {other:?}"))),
    };
    let s = minimum_distance(device, time, approach, height).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((s.distance, s.k, s.c, s.rule.to_string(), s.steps))
}

/// ISO 13857 Table 4's safety distance: (distance m, body part, row).
#[pyfunction]
#[pyo3(name = "_iso13857")]
pub fn iso13857(opening: &str, size: f64, slot_length: Option<f64>) -> PyResult<(f64, String, String)> {
    let opening = match opening {
        "slot" => Opening::Slot,
        "square" => Opening::Square,
        "round" => Opening::Round,
        other => return Err(PyValueError::new_err(format!("opening: expected slot, square or round, got {other:?}"))),
    };
    let r = reach_through(opening, size, slot_length).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((r.distance, r.body_part.to_string(), r.row))
}
