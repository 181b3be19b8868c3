//! A block on a tilted plane (thesis annex A.2): it sticks while the slope is below the
//! friction angle `atan μ_s` and slides above it with acceleration `g (sin θ − μ_d cos θ)`.

use nalgebra::Vector3;

use crate::dynamics::Base;
use crate::friction::{FrictionCoefficients, FrictionTable};
use crate::multibody::{Geometry, Inertia, MultiBody, Shape};
use crate::se3::{rotation_about_axis, Pose};
use crate::step::{step_into, InputError, Inputs, StepReport};
use crate::world::{ArticulationModel, Model, ModelError, State, StepOptions};

/// Settings of the incline experiment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incline {
    /// Slope, radians.
    pub angle: f64,
    /// Friction between block and plane.
    pub friction: FrictionCoefficients,
    /// Block mass, kg.
    pub mass: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Time step, s.
    pub timestep: f64,
}

/// A refused or failed incline.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum InclineError {
    /// A setting out of range.
    #[error("incline: {0}")]
    Setting(String),
    /// The model could not be built.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The step refused its inputs.
    #[error(transparent)]
    Inputs(#[from] InputError),
}

/// What the block did.
#[derive(Clone, Debug, PartialEq)]
pub struct InclineResult {
    /// Whether it slid (moved more than 1 µm down the slope).
    pub sliding: bool,
    /// Acceleration along the slope fitted to the motion (downhill positive), m/s².
    pub acceleration: f64,
    /// The closed form: `g (sin θ − μ_d cos θ)` when `tan θ > μ_s`, else 0.
    pub expected_acceleration: f64,
    /// Displacement down the slope at the end, m.
    pub displacement: f64,
    /// Largest penetration into the plane, m.
    pub max_penetration: f64,
    /// Time of each sample, s.
    pub time: Vec<f64>,
    /// Displacement down the slope at each sample, m.
    pub position: Vec<f64>,
    /// Whether every step's contact solve converged.
    pub converged: bool,
}

fn rigid(name: &str, shape: Shape, inertia: Inertia, material: &str) -> MultiBody {
    MultiBody::single(name, inertia, vec![Geometry { name: format!("{name}_shape"), shape, pose: Pose::identity(), material: material.into() }])
}

impl Incline {
    /// Runs the experiment: a 10 × 10 × 2 cm block released at rest on the slope.
    pub fn run(&self) -> Result<InclineResult, InclineError> {
        let f = self.friction;
        if !(f.static_mu.is_finite() && f.dynamic_mu >= 0.0 && f.dynamic_mu <= f.static_mu) {
            return Err(InclineError::Setting(format!("mu, mu_dynamic: expected 0 ≤ mu_dynamic ≤ mu, got {} and {}", f.static_mu, f.dynamic_mu)));
        }
        if !(self.angle.is_finite() && (0.0..std::f64::consts::FRAC_PI_2).contains(&self.angle)) {
            return Err(InclineError::Setting(format!("angle: expected radians in [0, π/2), got {}", self.angle)));
        }
        if !(self.mass > 0.0 && self.mass.is_finite() && self.duration > 0.0 && self.duration.is_finite()) {
            return Err(InclineError::Setting(format!("mass and duration: expected positive values, got {} kg and {} s", self.mass, self.duration)));
        }
        let half = Vector3::new(0.05, 0.05, 0.01);
        let tilt = rotation_about_axis(&Vector3::y(), self.angle);
        let options = StepOptions { timestep: self.timestep, ..Default::default() };
        let g = options.gravity.norm();
        let plane = rigid("plane", Shape::HalfSpace, Inertia::zero(), "plane");
        let block =
            rigid("block", Shape::Box { half_extents: half }, Inertia::solid_box(self.mass / (8.0 * half.product()), 2.0 * half, Vector3::zeros()), "block");
        let mut model = Model::new(
            vec![
                ArticulationModel { name: "plane".into(), body: plane, base: Base::Fixed, joint_damping: vec![] },
                ArticulationModel { name: "block".into(), body: block, base: Base::Free, joint_damping: vec![] },
            ],
            options,
        )?;
        model.friction = FrictionTable::uniform(self.friction);
        let normal = tilt * Vector3::z();
        // Downhill: gravity's component along the plane.
        let gravity = model.options.gravity;
        let along = gravity - normal * gravity.dot(&normal);
        let downhill = if along.norm() > 0.0 { along.normalize() } else { tilt * Vector3::x() };
        let start = Pose::new(tilt, normal * half[2]);
        let mut state = State::new(&model, &[Pose::new(tilt, Vector3::zeros()), start]);
        let steps = (self.duration / self.timestep).round() as usize;
        let mut time = Vec::with_capacity(steps);
        let mut position = Vec::with_capacity(steps);
        let mut max_penetration: f64 = 0.0;
        let mut converged = true;
        let mut report = StepReport::default();
        for _ in 0..steps {
            step_into(&model, &mut state, &Inputs::NONE, &mut report)?;
            converged &= report.solver.converged;
            let p = state.articulations[1].base_pose.translation;
            time.push(state.time);
            position.push((p - start.translation).dot(&downhill));
            max_penetration = max_penetration.max(-(p.dot(&normal) - half[2]));
        }
        let displacement = position.last().copied().unwrap_or(0.0);
        // Least-squares line v = a t + b through the step velocities: semi-implicit Euler gives
        // v_n exactly linear in n under a constant force, and the intercept absorbs the first
        // step (taken at the static coefficient when the block starts at rest).
        let mut velocity = Vec::with_capacity(position.len());
        let mut previous = 0.0;
        for x in &position {
            velocity.push((x - previous) / self.timestep);
            previous = *x;
        }
        let n = time.len() as f64;
        let (mt, mv) = (time.iter().sum::<f64>() / n, velocity.iter().sum::<f64>() / n);
        let (num, den) = time.iter().zip(&velocity).fold((0.0, 0.0), |(a, b), (t, v)| (a + (t - mt) * (v - mv), b + (t - mt) * (t - mt)));
        let acceleration = if den > 0.0 { num / den } else { 0.0 };
        let slides = self.angle.tan() > self.friction.static_mu;
        let expected_acceleration = if slides { g * (self.angle.sin() - self.friction.dynamic_mu * self.angle.cos()) } else { 0.0 };
        Ok(InclineResult { sliding: displacement > 1e-6, acceleration, expected_acceleration, displacement, max_penetration, time, position, converged })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(angle_deg: f64, mu: f64) -> InclineResult {
        Incline { angle: angle_deg.to_radians(), friction: FrictionCoefficients::same(mu), mass: 1.0, duration: 1.0, timestep: 1e-3 }.run().unwrap()
    }

    #[test]
    fn sticks_below_the_friction_angle_and_slides_above() {
        // Friction angle of μ = 0.5: 26.57°.
        for angle in [5.0, 15.0, 25.0, 26.0] {
            let r = run(angle, 0.5);
            assert!(!r.sliding && r.displacement.abs() < 1e-6, "{angle}°: moved {} m", r.displacement);
            assert!(r.converged);
        }
        for angle in [27.5, 30.0, 45.0, 60.0] {
            let r = run(angle, 0.5);
            assert!(r.sliding, "{angle}°");
            let rel = (r.acceleration - r.expected_acceleration).abs() / r.expected_acceleration;
            assert!(rel < 1e-6, "{angle}°: a = {} vs {} (rel {rel:e})", r.acceleration, r.expected_acceleration);
            assert!(r.max_penetration < 1e-8, "penetration {}", r.max_penetration);
        }
        // Static above dynamic: tan 30° = 0.577 sticks under μs = 0.6 and, with μs = 0.55,
        // slides at the dynamic coefficient's acceleration.
        let stick_slip = |mu_s: f64| {
            Incline { angle: 30f64.to_radians(), friction: FrictionCoefficients { static_mu: mu_s, dynamic_mu: 0.5 }, mass: 1.0, duration: 1.0, timestep: 1e-3 }
                .run()
                .unwrap()
        };
        assert!(!stick_slip(0.6).sliding);
        let r = stick_slip(0.55);
        let expected = 9.81 * (0.5 - 0.5 * 30f64.to_radians().cos());
        assert!(r.sliding && (r.acceleration - expected).abs() < 1e-6 * expected, "{} vs {expected}", r.acceleration);
        // Frictionless: g sin θ.
        let r = run(30.0, 0.0);
        assert!((r.acceleration - 9.81 * 0.5).abs() < 1e-9, "{}", r.acceleration);
    }
}
