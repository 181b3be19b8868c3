//! What the benchmark scenes share, and the engine's own scene: a collector that turns the step
//! reports of the timed steps into medians ([`SceneBench`]), with the heap allocations made
//! inside them when a counter is installed; and `sphere-plane` (the thesis's Table IV.6: an
//! elastic ball resting on a plane with 4 to 14 contacts, μ = 0 and 0.4). The hand's scenes
//! (`prehensa_hand::benchmarks`) use the same collector.

use nalgebra::Vector3;

use crate::dynamics::Base;
use crate::fem::{FemError, Formulation, Material, SurfaceCompliance, TetMesh};
use crate::friction::{FrictionCoefficients, FrictionTable};
use crate::stats::{median, percentile};
use crate::step::{step_into, ContactStatus, InputError, Inputs, StepReport};
use crate::world::{ArticulationModel, Model, ModelError, PadModel, State, StepOptions};
use crate::{Inertia, MultiBody, Pose};

/// Why an engine scene could not be run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The model could not be built.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A pad's mesh or compliance could not be built.
    #[error(transparent)]
    Fem(#[from] FemError),
    /// The step refused its inputs.
    #[error(transparent)]
    Inputs(#[from] InputError),
}

/// Timings and solver figures of one scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneBench {
    /// Scene name (with its case, e.g. `sphere-plane/8/mu0.4`).
    pub name: String,
    /// Timed steps.
    pub steps: usize,
    /// Median wall-clock seconds per step.
    pub median_step_s: f64,
    /// 99th percentile, s.
    pub p99_step_s: f64,
    /// Mean contacts per step (all detected), and mean pressing ones.
    pub contacts: f64,
    /// Mean contacts carrying a force.
    pub pressing: f64,
    /// Median Gauss–Seidel sweeps per step.
    pub iterations: f64,
    /// Median final residual, m/s.
    pub residual: f64,
    /// Steps whose solve did not reach its tolerance.
    pub unconverged: usize,
    /// Median seconds per stage.
    pub stages: Vec<(String, f64)>,
    /// Pad tetrahedra in the scene.
    pub pad_tets: usize,
    /// Heap allocations per timed step, when an allocation counter is installed
    /// ([`ALLOCATION_COUNTER`]).
    pub allocations_per_step: Option<f64>,
}

/// A process-wide count of heap allocations so far, installed by a binary that counts them (the
/// CLI's `count-allocations` feature): the scenes then report allocations per step.
pub static ALLOCATION_COUNTER: std::sync::OnceLock<fn() -> u64> = std::sync::OnceLock::new();

/// Collects step reports into a [`SceneBench`].
#[derive(Default)]
pub struct Collector {
    /// Seconds per timed step (the sum of its stages).
    pub totals: Vec<f64>,
    stages: Vec<(String, Vec<f64>)>,
    contacts: usize,
    /// Pressing contacts summed over the timed steps.
    pub pressing: usize,
    sweeps: Vec<f64>,
    residuals: Vec<f64>,
    unconverged: usize,
    allocations: Option<u64>,
}

impl Collector {
    pub fn add(&mut self, r: &StepReport) {
        self.totals.push(r.stages.iter().map(|(_, t)| t).sum());
        for (name, t) in &r.stages {
            match self.stages.iter_mut().find(|(n, _)| n == name) {
                Some((_, v)) => v.push(*t),
                None => self.stages.push((name.to_string(), vec![*t])),
            }
        }
        self.contacts += r.contacts.len();
        self.pressing += r.contacts.iter().filter(|c| c.status != ContactStatus::Open).count();
        self.sweeps.push(r.solver.sweeps as f64);
        self.residuals.push(r.solver.residual);
        self.unconverged += usize::from(!r.solver.converged);
    }

    pub fn finish(mut self, name: String, pad_tets: usize) -> SceneBench {
        let n = self.totals.len();
        SceneBench {
            name,
            steps: n,
            median_step_s: median(&mut self.totals.clone()),
            p99_step_s: percentile(&mut self.totals, 0.99),
            contacts: self.contacts as f64 / n.max(1) as f64,
            pressing: self.pressing as f64 / n.max(1) as f64,
            iterations: median(&mut self.sweeps),
            residual: median(&mut self.residuals),
            unconverged: self.unconverged,
            stages: self.stages.into_iter().map(|(n, mut v)| (n, median(&mut v))).collect(),
            pad_tets,
            allocations_per_step: self.allocations.map(|a| a as f64 / n.max(1) as f64),
        }
    }
}

/// Runs `warmup + steps` steps (`step(k, report)` does step k into the reused report) and
/// collects the last `steps` reports; with an allocation counter installed, the allocations made
/// inside the timed steps are counted (the collector's own bookkeeping outside them).
pub fn collect<E>(warmup: usize, steps: usize, mut step: impl FnMut(usize, &mut StepReport) -> Result<(), E>) -> Result<Collector, E> {
    let mut out = Collector::default();
    let counter = ALLOCATION_COUNTER.get();
    let mut report = StepReport::default();
    for k in 0..warmup + steps {
        let before = counter.map(|c| c());
        step(k, &mut report)?;
        if k >= warmup {
            if let (Some(c), Some(b)) = (counter, before) {
                *out.allocations.get_or_insert(0) += c() - b;
            }
            out.add(&report);
        }
    }
    Ok(out)
}

/// The thesis's Table IV.6 case: an elastic ball (E = 10 MPa, ν = 0.49, the thesis's rubber) on
/// a rigid core resting on a plane; its mesh resolution and weight set how many nodes touch.
pub fn sphere_plane(steps: usize, warmup: usize) -> Result<Vec<SceneBench>, BenchError> {
    let mut out = Vec::new();
    // (resolution, mass kg): chosen to press about 4, 6, 8 and 14 nodes onto the plane.
    for (resolution, mass) in [(6, 0.3), (10, 1.5), (8, 10.0), (10, 12.0)] {
        for mu in [0.0, 0.4] {
            let radius = 0.02;
            let mesh = TetMesh::sphere(radius, resolution).map_err(FemError::from)?;
            let fixed: Vec<usize> = (0..mesh.nodes().len()).filter(|&v| mesh.nodes()[v].norm() < 0.6 * radius).collect();
            let material = Material { young: 1.0e7, poisson: 0.49 };
            let compliance = SurfaceCompliance::compute(&mesh, &material, Formulation::AverageNodalPressure, &fixed).map_err(FemError::from)?;
            let weld = |name: &str, shape: Option<crate::Shape>, inertia: Inertia| {
                let geometries = shape
                    .into_iter()
                    .map(|shape| crate::Geometry { name: format!("{name}_shape"), shape, pose: Pose::identity(), material: "steel".into() })
                    .collect();
                MultiBody::single(name, inertia, geometries)
            };
            let mut model = Model::new(
                vec![
                    ArticulationModel {
                        name: "plane".into(),
                        body: weld("plane", Some(crate::Shape::HalfSpace), Inertia::zero()),
                        base: Base::Fixed,
                        joint_damping: vec![],
                    },
                    ArticulationModel {
                        name: "ball".into(),
                        body: weld("ball", None, Inertia::solid_sphere(mass, radius)),
                        base: Base::Free,
                        joint_damping: vec![],
                    },
                ],
                StepOptions::default(),
            )?;
            model.friction = FrictionTable::uniform(FrictionCoefficients::same(mu));
            let mut pad = PadModel::new("ball", 1, 0, "rubber", &mesh, &compliance);
            pad.damping_time = 0.01;
            model.add_pad(pad)?;
            let zmin = mesh.nodes().iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
            // Slightly tilted so that friction has work to do.
            let start = Pose::from_xyz_rpy(Vector3::new(0.0, 0.0, -zmin), Vector3::new(0.05, 0.03, 0.0));
            let mut state = State::new(&model, &[Pose::identity(), start]);
            state.articulations[1].v[0] = 0.01;
            let c = collect(warmup.max(500), steps, |_, report| step_into(&model, &mut state, &Inputs::NONE, report).map_err(BenchError::from))?;
            let pressing = (c.pressing as f64 / c.totals.len().max(1) as f64).round() as usize;
            out.push(c.finish(format!("sphere-plane/{pressing}/mu{mu}"), mesh.tets().len()));
        }
    }
    Ok(out)
}
