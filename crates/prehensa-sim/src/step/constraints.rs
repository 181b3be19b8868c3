//! Scalar velocity constraints on one generalised coordinate, felt through the articulation's
//! own step matrix `A = M + hB + h²K`, with an impulse `λ` along `sign · e_k` and the row's
//! velocity `u = sign · v⁺_k + c λ − bound`:
//!
//! - a joint limit: `λ ≥ 0`, `u ≥ 0`, `λ u = 0`, no compliance (`sign · v⁺_k ≥ bound`); a locked
//!   coordinate's limit is bilateral, `λ` free and `u = 0`;
//! - an elastic–plastic hinge (`hinge.rs`): `λ` within `[lower, upper] = ±h M_y`, `u = 0` inside,
//!   `u ≤ 0` at the upper bound and `u ≥ 0` at the lower, the hinge's spring as the compliance
//!   `c = 1 / (h² k)`.
//!
//! Like a contact (`assemble.rs`), a row lives in half-solved form: `ẑ = D^{-1/2} L⁻ᵀ (sign e_k)`
//! on the coordinate and its ancestors, `sign · v_k = sign · v_free,k + ẑᵀ ŷ`.

use super::assemble::half_solve_on;
use super::workspace::VelocitySystem;

/// What a row is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) enum RowKind {
    /// A joint limit.
    #[default]
    Limit,
    /// The model's elastic–plastic hinge of this index.
    Hinge(usize),
}

/// One scalar constraint.
#[derive(Clone, Debug, Default)]
pub(crate) struct Row {
    pub kind: RowKind,
    pub articulation: usize,
    /// The generalised coordinate.
    pub coordinate: usize,
    /// +1 for a lower bound on the coordinate's velocity, −1 for an upper one.
    pub sign: f64,
    /// The coordinate and its ancestors in the factor, ascending.
    pub support: Vec<usize>,
    /// `ẑ` on the support.
    pub half: Vec<f64>,
    /// `sign · v_free,k`.
    pub free: f64,
    /// Lowest allowed value of `sign · v_k` (a limit), the target velocity (a hinge).
    pub bound: f64,
    /// The impulse's bounds, and its compliance (velocity per impulse).
    pub lower: f64,
    pub upper: f64,
    pub compliance: f64,
    /// Accumulated impulse.
    pub lambda: f64,
    /// `sign e_kᵀ A⁻¹ sign e_k = ‖ẑ‖²`.
    pub weight: f64,
}

impl Row {
    /// Makes this the limit row on `coordinate` of `articulation`, its half-solve from the
    /// factor (`scratch`: a zeroed full-length vector, left zeroed).
    pub fn set(&mut self, articulation: usize, coordinate: usize, sign: f64, bound: f64, systems: &[VelocitySystem], scratch: &mut [f64]) {
        let system = &systems[articulation];
        self.kind = RowKind::Limit;
        self.lower = 0.0;
        self.upper = f64::INFINITY;
        self.compliance = 0.0;
        self.articulation = articulation;
        self.coordinate = coordinate;
        self.sign = sign;
        self.bound = bound;
        self.lambda = 0.0;
        system.factor.closure(&[coordinate], &mut self.support);
        self.half.clear();
        self.half.resize(self.support.len(), 0.0);
        let half = &mut self.half;
        let at = self.support.binary_search(&coordinate).expect("the closure holds the coordinate");
        half_solve_on(system, &self.support, scratch, |t| if t == at { sign } else { 0.0 }, |t, z| half[t] = z);
        self.weight = self.half.iter().map(|z| z * z).sum();
        self.free = sign * system.velocity[coordinate];
    }

    /// Starts from impulse `lambda` (within the bounds), applied to the half-solved impulses.
    pub fn warm_start(&mut self, lambda: f64, systems: &mut [VelocitySystem]) {
        self.lambda = lambda.clamp(self.lower, self.upper);
        self.apply(self.lambda, systems);
    }

    /// `ŷ += ẑ δ`.
    pub fn apply(&self, delta: f64, systems: &mut [VelocitySystem]) {
        let y = systems[self.articulation].half_impulse.as_mut_slice();
        for (&k, z) in self.support.iter().zip(&self.half) {
            y[k] += z * delta;
        }
    }

    /// `sign · v_k` now.
    pub fn value(&self, systems: &[VelocitySystem]) -> f64 {
        let y = systems[self.articulation].half_impulse.as_slice();
        self.free + self.support.iter().zip(&self.half).map(|(&k, z)| z * y[k]).sum::<f64>()
    }

    /// The row's velocity `u = sign · v_k + c λ − bound` (zero, or of the bound's sign, at a
    /// solution).
    pub fn velocity(&self, systems: &[VelocitySystem]) -> f64 {
        self.value(systems) + self.compliance * self.lambda - self.bound
    }

    /// One projected Gauss–Seidel update.
    pub fn relax(&mut self, systems: &mut [VelocitySystem]) {
        let diagonal = self.weight + self.compliance;
        if !(diagonal > 0.0) {
            return;
        }
        let new_lambda = (self.lambda - self.velocity(systems) / diagonal).clamp(self.lower, self.upper);
        let delta = new_lambda - self.lambda;
        if delta != 0.0 {
            self.apply(delta, systems);
            self.lambda = new_lambda;
        }
    }

    /// The natural-map residual `|λ − clamp(λ − r u)| / r` with `r = 1 / (W + c)`, velocity
    /// units (for a limit, `|min(λ W, u)|`).
    pub fn residual(&self, systems: &[VelocitySystem]) -> f64 {
        let diagonal = self.weight + self.compliance;
        let u = self.velocity(systems);
        if !(diagonal > 0.0) {
            return u.min(0.0).abs();
        }
        (self.lambda - (self.lambda - u / diagonal).clamp(self.lower, self.upper)).abs() * diagonal
    }
}
