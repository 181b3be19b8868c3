//! Hard joint limits as unilateral rows: `q + h v⁺` must stay within `[lower, upper]`.

use super::constraints::Row;
use super::workspace::VelocitySystem;
use crate::world::{ArticulationState, Model};

/// Adds a row (into the pool `rows`, `live` of them in use) for every limit the current
/// velocities would cross that has none yet. Returns whether any row was added.
pub(crate) fn add_crossed(model: &Model, articulations: &[ArticulationState], systems: &[VelocitySystem], rows: &mut Vec<Row>, live: &mut usize) -> bool {
    let h = model.options.timestep;
    let mut added = false;
    for (a, art) in model.articulations.iter().enumerate() {
        let nb = art.base.dof();
        let st = &articulations[a];
        for (j, &(lo, hi)) in art.body.limits().iter().enumerate() {
            let next = st.q[j] + h * systems[a].velocity[nb + j];
            for (sign, limit, crossed) in [(1.0, lo, next < lo), (-1.0, hi, next > hi)] {
                if crossed && !rows[..*live].iter().any(|r| (r.articulation, r.coordinate, r.sign) == (a, nb + j, sign)) {
                    if *live == rows.len() {
                        rows.push(Row::default());
                    }
                    rows[*live].set(a, nb + j, sign, sign * (limit - st.q[j]) / h, systems);
                    *live += 1;
                    added = true;
                }
            }
        }
    }
    added
}
