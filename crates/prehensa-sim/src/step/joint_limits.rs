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
        let row = push_limit(rows, live, (a, coordinate, sign), sign * (limit - articulations[a].q[j]) / h, locked(lo, hi), systems, scratch);
        row.warm_start(lambda, systems);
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
            // A locked coordinate: its one bilateral row, for a crossing either way.
            let sides: &[(f64, f64, bool)] = if locked(lo, hi) { &[(1.0, lo, next != lo)] } else { &[(1.0, lo, next < lo), (-1.0, hi, next > hi)] };
            for &(sign, limit, crossed) in sides {
                let has_row = rows[..*live].iter().any(|r| r.kind == RowKind::Limit && (r.articulation, r.coordinate, r.sign) == (a, nb + j, sign));
                if crossed && !has_row {
                    push_limit(rows, live, (a, nb + j, sign), sign * (limit - st.q[j]) / h, locked(lo, hi), systems, scratch);
                    added = true;
                }
            }
        }
    }
    added
}

/// Makes the next row of the pool (`live` of them in use) the limit row on `(articulation,
/// coordinate, sign)` with velocity bound `bound`, bilateral if the coordinate is `locked`.
#[allow(clippy::too_many_arguments)]
fn push_limit<'a>(
    rows: &'a mut Vec<Row>,
    live: &mut usize,
    (articulation, coordinate, sign): (usize, usize, f64),
    bound: f64,
    locked: bool,
    systems: &[VelocitySystem],
    scratch: &mut [f64],
) -> &'a mut Row {
    if *live == rows.len() {
        rows.push(Row::default());
    }
    let row = &mut rows[*live];
    *live += 1;
    row.set(articulation, coordinate, sign, bound, systems, scratch);
    if locked {
        row.lower = f64::NEG_INFINITY;
    }
    row
}

/// Whether a coordinate's range is a single value (held by one bilateral row).
fn locked(lower: f64, upper: f64) -> bool {
    upper <= lower
}
