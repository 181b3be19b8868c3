//! Hard joint limits as unilateral rows: `q + h v⁺` must stay within `[lower, upper]`.
//!
//! A locked coordinate (`upper <= lower`, the middle finger's MCP abduction) has one bilateral
//! row — an impulse of either sign holding `q + h v⁺ = lower` — rather than a lower and an upper
//! row in exact opposition, whose two columns of the Delassus operator would cancel and leave a
//! null direction in every island the finger joins.

use super::constraints::{Row, RowKind};
use super::workspace::VelocitySystem;
use crate::world::{ArticulationState, Model};

/// Adds the rows of the limits that held last step (`held`: articulation, coordinate, sign,
/// impulse), each starting from its impulse, applied to the half-solved impulses.
pub(crate) fn add_held(
    model: &Model,
    articulations: &[ArticulationState],
    systems: &mut [VelocitySystem],
    held: &[(usize, usize, f64, f64)],
    rows: &mut Vec<Row>,
    live: &mut usize,
    scratch: &mut [f64],
) {
    let h = model.options.timestep;
    for &(a, coordinate, sign, lambda) in held {
        let art = &model.articulations[a];
        let j = coordinate - art.base.dof();
        let (lo, hi) = art.body.limits()[j];
        let limit = if sign > 0.0 { lo } else { hi };
        if *live == rows.len() {
            rows.push(Row::default());
        }
        let row = &mut rows[*live];
        row.set(a, coordinate, sign, sign * (limit - articulations[a].q[j]) / h, systems, scratch);
        if locked(lo, hi) {
            row.lower = f64::NEG_INFINITY;
        }
        row.warm_start(lambda, systems);
        *live += 1;
    }
}

/// Adds a row (into the pool `rows`, `live` of them in use) for every limit the current
/// velocities (`systems[a].velocity`, constrained) would cross that has none yet. Returns
/// whether any row was added.
pub(crate) fn add_crossed(
    model: &Model,
    articulations: &[ArticulationState],
    systems: &[VelocitySystem],
    rows: &mut Vec<Row>,
    live: &mut usize,
    scratch: &mut [f64],
) -> bool {
    let h = model.options.timestep;
    let mut added = false;
    for (a, art) in model.articulations.iter().enumerate() {
        let nb = art.base.dof();
        let st = &articulations[a];
        for (j, &(lo, hi)) in art.body.limits().iter().enumerate() {
            let next = st.q[j] + h * systems[a].constrained[nb + j];
            if locked(lo, hi) {
                let has_row = rows[..*live].iter().any(|r| r.kind == RowKind::Limit && (r.articulation, r.coordinate) == (a, nb + j));
                if next != lo && !has_row {
                    if *live == rows.len() {
                        rows.push(Row::default());
                    }
                    rows[*live].set(a, nb + j, 1.0, (lo - st.q[j]) / h, systems, scratch);
                    rows[*live].lower = f64::NEG_INFINITY;
                    *live += 1;
                    added = true;
                }
                continue;
            }
            for (sign, limit, crossed) in [(1.0, lo, next < lo), (-1.0, hi, next > hi)] {
                let has_row = rows[..*live].iter().any(|r| r.kind == RowKind::Limit && (r.articulation, r.coordinate, r.sign) == (a, nb + j, sign));
                if crossed && !has_row {
                    if *live == rows.len() {
                        rows.push(Row::default());
                    }
                    rows[*live].set(a, nb + j, sign, sign * (limit - st.q[j]) / h, systems, scratch);
                    *live += 1;
                    added = true;
                }
            }
        }
    }
    added
}

/// Whether a coordinate's range is a single value (held by one bilateral row).
fn locked(lower: f64, upper: f64) -> bool {
    upper <= lower
}
