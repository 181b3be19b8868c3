//! Scalar unilateral velocity constraints (joint limits): `Σ_a J_a · v⁺_a ≥ bound` with an impulse
//! `λ ≥ 0` along `J_aᵀ`, felt through each articulation's own step matrix `A_a = M + hB + h²K`.

use nalgebra::DVector;

use super::VelocitySystem;

/// One articulation's share of a row: its generalised direction and the velocity response
/// `A⁻¹ Jᵀ` to a unit impulse.
pub(crate) struct RowPart {
    pub articulation: usize,
    pub direction: DVector<f64>,
    pub response: DVector<f64>,
}

/// One unilateral constraint.
pub(crate) struct Row {
    pub parts: Vec<RowPart>,
    /// Lowest allowed value of `Σ J · v⁺`.
    pub bound: f64,
    /// Accumulated impulse (≥ 0).
    pub lambda: f64,
    /// `Σ J A⁻¹ Jᵀ`.
    pub weight: f64,
}

impl Row {
    /// A row from its parts; responses are computed from the articulations' factors.
    pub fn new(parts: Vec<(usize, DVector<f64>)>, bound: f64, systems: &[VelocitySystem]) -> Row {
        let parts: Vec<RowPart> = parts
            .into_iter()
            .map(|(articulation, direction)| {
                let response = systems[articulation].factor.solve(&direction);
                RowPart { articulation, direction, response }
            })
            .collect();
        let weight = parts.iter().map(|p| p.direction.dot(&p.response)).sum();
        Row { parts, bound, lambda: 0.0, weight }
    }

    pub fn value(&self, systems: &[VelocitySystem]) -> f64 {
        self.parts.iter().map(|p| p.direction.dot(&systems[p.articulation].velocity)).sum()
    }

    /// One projected Gauss–Seidel update.
    pub fn relax(&mut self, systems: &mut [VelocitySystem]) {
        if !(self.weight > 0.0) {
            return;
        }
        let new_lambda = (self.lambda + (self.bound - self.value(systems)) / self.weight).max(0.0);
        let delta = new_lambda - self.lambda;
        if delta != 0.0 {
            for p in &self.parts {
                systems[p.articulation].velocity.axpy(delta, &p.response, 1.0);
            }
            self.lambda = new_lambda;
        }
    }

    /// Complementarity residual `|min(λ W, J v − bound)|`, velocity units.
    pub fn residual(&self, systems: &[VelocitySystem]) -> f64 {
        (self.lambda * self.weight).min(self.value(systems) - self.bound).abs()
    }
}
