//! One time step: `step(&Model, &mut State, &Inputs) -> StepReport`.
//!
//! Moreau–Jean time stepping in velocity/impulse form (thesis §IV.3.3.5.2), each stage in its own
//! module: free motion (semi-implicit Euler with the actuation's stiffness and damping implicit,
//! `(M + h B + h² K) v_free = M v + h (f − c)`, unconditionally stable for positive K and B) →
//! collision → contact assembly (Delassus operator, pads' compliance) → frictional contact and
//! joint-limit solve (block Gauss–Seidel, exact Coulomb cones) → pad deformation → integration →
//! checks with rollback.

mod assemble;
mod checks;
mod collide;
mod constraints;
pub mod coulomb;
mod free_motion;
mod integrate;
mod joint_limits;
pub mod kernels;
mod pads;
mod report;
mod solve;

pub use report::{Contact, ContactKey, ContactStatus, Fallback, SolverReport, StepReport};

use std::time::Instant;

use nalgebra::{DMatrix, DVector, Vector3};

use crate::world::{Model, State};

/// Generalised actuation of one articulation for one step, linear in the end-of-step velocity:
/// `τ(v⁺) = force − stiffness · (h v⁺) − damping · v⁺`.
#[derive(Clone, Debug)]
pub struct Actuation {
    /// Generalised force at the start of the step (spring and damper terms of the targets included).
    pub force: DVector<f64>,
    /// Stiffness to treat implicitly (symmetric positive semi-definite), generalised units.
    pub stiffness: DMatrix<f64>,
    /// Damping to treat implicitly (symmetric positive semi-definite), generalised units.
    pub damping: DMatrix<f64>,
}

impl Actuation {
    /// No actuation for `nv` degrees of freedom.
    pub fn zero(nv: usize) -> Self {
        Self { force: DVector::zeros(nv), stiffness: DMatrix::zeros(nv, nv), damping: DMatrix::zeros(nv, nv) }
    }
}

/// What acts on the world during one step: one actuation per articulation, in model order.
#[derive(Clone, Debug)]
pub struct Inputs {
    /// Per articulation.
    pub actuation: Vec<Actuation>,
}

/// The contacts the collision stage finds at the current state with `options` (the model's own,
/// `model.options.contact`, give what the next step sees): every rigid pair, pad node and pad–pad
/// contact within the margin, forces zero and status open — a query, no motion. Pad surfaces
/// are refreshed to the state's poses and deformations, as the step does.
pub fn detect_contacts(model: &Model, options: &crate::world::ContactOptions, state: &mut State) -> Vec<Contact> {
    let poses = collide::body_poses(model, state);
    collide::update_pads(model, state, &poses);
    let shapes = collide::placed_shapes(model, &poses);
    let mut found = Vec::new();
    collide::detect(model, options, state, &poses, &shapes, &mut found);
    found.iter().map(|c| c.reported(model, Vector3::zeros(), ContactStatus::Open)).collect()
}

/// Advances the world by one time step.
pub fn step(model: &Model, state: &mut State, inputs: &Inputs) -> StepReport {
    let h = model.options.timestep;
    let mut report = StepReport::default();
    let mut clock = Instant::now();
    let mut lap = |report: &mut StepReport, name: &'static str| {
        let now = Instant::now();
        report.stages.push((name, (now - clock).as_secs_f64()));
        clock = now;
    };
    state.last_good.clone_from(&state.articulations);
    let mut systems = Vec::with_capacity(model.articulations.len());
    let mut failures: Vec<Option<String>> = vec![None; model.articulations.len()];
    for (i, art) in model.articulations.iter().enumerate() {
        let zero;
        let actuation = match inputs.actuation.get(i) {
            Some(a) if a.force.len() == art.nv() => a,
            _ => {
                zero = Actuation::zero(art.nv());
                &zero
            }
        };
        match free_motion::solve(art, &state.articulations[i], actuation, &model.options) {
            Ok(system) => systems.push(system),
            Err(reason) => {
                // Keep the articulation in place this step; the checks below roll it back.
                failures[i] = Some(reason);
                systems.push(free_motion::at_rest(art));
            }
        }
    }
    lap(&mut report, "free_motion");
    let poses = collide::body_poses(model, state);
    collide::update_pads(model, state, &poses);
    let shapes = collide::placed_shapes(model, &poses);
    let mut found = Vec::new();
    collide::detect(model, &model.options.contact, state, &poses, &shapes, &mut found);
    lap(&mut report, "collision");
    let mut blocks = assemble::assemble(model, state, &poses, &systems, &found);
    // Warm start: last step's impulse of the same contact, kept inside this step's cone.
    let mut impulse: Vec<Vector3<f64>> = found
        .iter()
        .map(|c| match state.warm_start.binary_search_by(|(k, _)| k.cmp(&c.key)) {
            Ok(i) => coulomb::project_on_cone(&state.warm_start[i].1, c.friction.static_mu),
            Err(_) => Vector3::zeros(),
        })
        .collect();
    let mut status = vec![ContactStatus::Open; found.len()];
    solve::warm_start(&mut blocks, &impulse, &mut systems);
    lap(&mut report, "assembly");
    // Limits join when the velocities would cross them; impulses on one row move the others, so
    // crossed limits are looked for again after each solve.
    let mut rows = Vec::new();
    let mut limit_tags = Vec::new();
    joint_limits::add_crossed(model, state, &systems, &mut rows, &mut limit_tags);
    let options = &model.options.contact;
    for _round in 0..4 {
        let r = solve::solve(&mut blocks, &mut impulse, &mut status, &mut rows, &mut systems, options.max_sweeps, options.tolerance, options.proximal);
        report.solver = SolverReport { sweeps: report.solver.sweeps + r.sweeps, ..r };
        if !joint_limits::add_crossed(model, state, &systems, &mut rows, &mut limit_tags) {
            break;
        }
    }
    report.active_limits = rows.iter().filter(|r| r.lambda > 0.0).count();
    lap(&mut report, "solve");
    pads::update(model, state, &poses, &found, &impulse);
    let mut warm: Vec<(ContactKey, Vector3<f64>)> = found.iter().zip(&impulse).map(|(c, p)| (c.key, *p)).collect();
    warm.sort_unstable_by(|x, y| x.0.cmp(&y.0));
    warm.dedup_by(|x, y| x.0 == y.0);
    state.warm_start = warm;
    report.contacts = found.iter().zip(&impulse).zip(&status).map(|((c, p), s)| c.reported(model, p / h, *s)).collect();
    lap(&mut report, "deformation");
    for (i, art) in model.articulations.iter().enumerate() {
        if failures[i].is_none() {
            integrate::advance(art, &mut state.articulations[i], &systems[i].velocity, h);
        }
    }
    lap(&mut report, "integrate");
    for (i, art) in model.articulations.iter().enumerate() {
        let failure = failures[i].take().or_else(|| checks::check(&state.articulations[i], model.options.max_speed));
        if let Some(reason) = failure {
            checks::restore(&mut state.articulations[i], &state.last_good[i]);
            report.fallbacks.push(Fallback { articulation: art.name.clone(), reason });
        }
    }
    lap(&mut report, "checks");
    state.time += h;
    report.time = state.time;
    report
}

/// The linear system of one articulation's velocity update, kept for the constraint stages.
pub(crate) struct VelocitySystem {
    /// Factor of `M + h B + h² K`.
    pub factor: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    /// End-of-step velocity (free motion, then constrained).
    pub velocity: DVector<f64>,
}
