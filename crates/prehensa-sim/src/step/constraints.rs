//! Scalar unilateral velocity constraints on one generalised coordinate (joint limits):
//! `sign · v⁺_k ≥ bound` with an impulse `λ ≥ 0` along `sign · e_k`, felt through the
//! articulation's own step matrix `A = M + hB + h²K`.

use super::workspace::VelocitySystem;

/// One unilateral constraint.
#[derive(Clone, Debug, Default)]
pub(crate) struct Row {
    pub articulation: usize,
    /// The generalised coordinate.
    pub coordinate: usize,
    /// +1 for a lower bound on the coordinate's velocity, −1 for an upper one.
    pub sign: f64,
    /// Velocity response `A⁻¹ (sign e_k)` to a unit impulse.
    pub response: Vec<f64>,
    /// Lowest allowed value of `sign · v_k`.
    pub bound: f64,
    /// Accumulated impulse (≥ 0).
    pub lambda: f64,
    /// `sign e_kᵀ A⁻¹ sign e_k`.
    pub weight: f64,
}

impl Row {
    /// Makes this the row on `coordinate` of `articulation`, its response from the factor.
    pub fn set(&mut self, articulation: usize, coordinate: usize, sign: f64, bound: f64, systems: &[VelocitySystem]) {
        let system = &systems[articulation];
        self.articulation = articulation;
        self.coordinate = coordinate;
        self.sign = sign;
        self.bound = bound;
        self.lambda = 0.0;
        self.response.clear();
        self.response.resize(system.velocity.len(), 0.0);
        self.response[coordinate] = sign;
        system.factor.solve_in_place(&mut self.response);
        self.weight = sign * self.response[coordinate];
    }

    /// Starts from impulse `lambda` (≥ 0), applied to the velocities.
    pub fn warm_start(&mut self, lambda: f64, systems: &mut [VelocitySystem]) {
        self.lambda = lambda.max(0.0);
        for (v, r) in systems[self.articulation].velocity.iter_mut().zip(&self.response) {
            *v += self.lambda * r;
        }
    }

    pub fn value(&self, systems: &[VelocitySystem]) -> f64 {
        self.sign * systems[self.articulation].velocity[self.coordinate]
    }

    /// One projected Gauss–Seidel update.
    pub fn relax(&mut self, systems: &mut [VelocitySystem]) {
        if !(self.weight > 0.0) {
            return;
        }
        let new_lambda = (self.lambda + (self.bound - self.value(systems)) / self.weight).max(0.0);
        let delta = new_lambda - self.lambda;
        if delta != 0.0 {
            for (v, r) in systems[self.articulation].velocity.iter_mut().zip(&self.response) {
                *v += delta * r;
            }
            self.lambda = new_lambda;
        }
    }

    /// Complementarity residual `|min(λ W, J v − bound)|`, velocity units.
    pub fn residual(&self, systems: &[VelocitySystem]) -> f64 {
        (self.lambda * self.weight).min(self.value(systems) - self.bound).abs()
    }
}
