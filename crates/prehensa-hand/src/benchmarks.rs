//! The benchmark scenes `prehensa bench` times step by step (single thread, after a warm-up):
//! `hand-free` (the padded hand tracking a fast motion, touching nothing), `grasp-rigid` (power
//! grasp of a cylinder with bone capsules only), `grasp-soft` (the same with every pad), and
//! `sphere-plane` (the thesis's Table IV.6: an elastic ball resting on a plane with 4 to 14
//! contacts, μ = 0 and 0.4), and `two-hands-sheet` (both padded hands, palms up, carrying a
//! 1 mm × 500 mm × 300 mm steel sheet on their fingertips and thumbs).

use nalgebra::{Vector3, Vector6};
use prehensa_sim::dynamics::Base;
use prehensa_sim::fem::{Formulation, Material, SurfaceCompliance, TetMesh};
use prehensa_sim::friction::{FrictionCoefficients, FrictionTable};
use prehensa_sim::step::{step_into, ContactStatus, Inputs, StepReport};
use prehensa_sim::world::{ArticulationModel, Model, PadModel, State, StepOptions};
use prehensa_sim::{Body, Inertia, Joint, JointKind, MultiBody, Pose};

use crate::controllers::FingerControl;
use crate::experiments::power_grasp::PowerGrasp;
use crate::hand::Hand;
use crate::scene::Scene;
use crate::simulation::Simulation;

/// Names `run_scene` knows.
pub const SCENES: [&str; 5] = ["hand-free", "grasp-rigid", "grasp-soft", "two-hands-sheet", "sphere-plane"];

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

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(((v.len() as f64 - 1.0) * p).round() as usize).copied().unwrap_or(0.0)
}

/// Collects step reports into a [`SceneBench`].
#[derive(Default)]
struct Collector {
    totals: Vec<f64>,
    stages: Vec<(String, Vec<f64>)>,
    contacts: usize,
    pressing: usize,
    sweeps: Vec<f64>,
    residuals: Vec<f64>,
    unconverged: usize,
    allocations: Option<u64>,
}

impl Collector {
    fn add(&mut self, r: &StepReport) {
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

    fn finish(mut self, name: String, pad_tets: usize) -> SceneBench {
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
fn collect(warmup: usize, steps: usize, mut step: impl FnMut(usize, &mut StepReport) -> Result<(), String>) -> Result<Collector, String> {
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

fn pad_tets(sim: &Simulation, hand: &Hand) -> usize {
    if sim.model().pads.is_empty() {
        return 0;
    }
    hand.pads().map(|p| p.iter().map(|p| p.mesh.tets().len()).sum()).unwrap_or(0)
}

/// The padded hand tracking a fast motion (palm ±5 cm at 2 Hz with ±30° rotation, fingers
/// flexing from rest to 35 % of their range) with nothing to touch.
fn hand_free(hand: &Hand, steps: usize, warmup: usize) -> Result<SceneBench, String> {
    let mut scene = Scene::new();
    let palm0 = Pose::from_translation(Vector3::new(0.0, 0.0, 1.0));
    scene.add_hand("hand", hand.clone(), FingerControl::JointPd, 1.0, 1.0, palm0);
    let mut sim = Simulation::new(&scene).map_err(|e| e.to_string())?;
    let limits = hand.joint_limits();
    let mut q = vec![0.0; limits.len()];
    // Warmed up over one whole period of the motion (0.5 s), so that the timed steps meet no
    // posture the step has not seen.
    let out = collect(warmup.max(500), steps, |k, report| {
        let t = k as f64 * scene.timestep;
        let w = 2.0 * std::f64::consts::PI * 2.0;
        let offset = Vector3::new(0.05 * (w * t).sin(), 0.05 * (w * t).cos(), 0.02 * (2.0 * w * t).sin());
        let pose = Pose::from_xyz_rpy(palm0.translation + offset, Vector3::new(0.5 * (w * t).sin(), 0.3 * (w * t).cos(), 0.0));
        let twist = Vector6::zeros();
        // From rest (abduction 0) to 35 % of each joint's way to its upper limit: tracking
        // without the fingers or palm pads closing on each other.
        let s = 0.175 - 0.175 * (w * t).cos();
        for (qj, (lo, hi)) in q.iter_mut().zip(&limits) {
            let rest = 0.0_f64.clamp(*lo, *hi);
            *qj = rest + s * (hi - rest);
        }
        sim.set_hand_target("hand", Some(pose), Some(twist), Some(&q), None).map_err(|e| e.to_string())?;
        sim.step_into(report);
        Ok(())
    })?;
    let tets = pad_tets(&sim, hand);
    Ok(out.finish("hand-free".into(), tets))
}

/// The power grasp, timed while holding.
fn grasp(hand: &Hand, pads: bool, steps: usize, warmup: usize) -> Result<SceneBench, String> {
    let experiment = PowerGrasp { pads, ..Default::default() };
    let (_, mut sim) = experiment.grasped(hand).map_err(|e| e.to_string())?;
    let out = collect(warmup, steps, |_, report| {
        sim.step_into(report);
        Ok(())
    })?;
    let tets = pad_tets(&sim, hand);
    Ok(out.finish(if pads { "grasp-soft" } else { "grasp-rigid" }.into(), tets))
}

/// Both padded hands palm up, 12 cm apart, fingers pointing outwards and raised 22° at the
/// knuckles, thumbs extended, carrying a 1 × 500 × 300 mm steel sheet (1.18 kg) on their pulps;
/// timed once it has settled.
fn two_hands_sheet(steps: usize, warmup: usize) -> Result<SceneBench, String> {
    use crate::anatomy::{dof_index, Finger, Side};
    use crate::scene::{BodyShape, SceneBody};
    use prehensa_sim::se3::rotation_about_axis;
    let right = Hand::default_hand(Side::Right);
    let left = Hand::default_hand(Side::Left);
    let limits = right.joint_limits();
    let mut q = vec![0.0; limits.len()];
    for (k, deg) in [0.0_f64, -25.0, 10.0, 0.0].iter().enumerate() {
        q[dof_index(Finger::Thumb, k)] = deg.to_radians();
    }
    for f in [Finger::Index, Finger::Middle, Finger::Ring, Finger::Little] {
        q[dof_index(f, 1)] = 22f64.to_radians();
    }
    let q: Vec<f64> = q.iter().zip(&limits).map(|(v, (lo, hi))| v.clamp(*lo, *hi)).collect();
    // The highest pad point palm up: the most palmar (lowest z in the palm frame) pad node.
    let links = right.forward_kinematics(&q).map_err(|e| e.to_string())?;
    let mut palmar: f64 = 0.0;
    for pad in right.pads().map_err(|e| e.to_string())? {
        let pose = links.iter().find(|(n, _)| *n == pad.link).map(|(_, p)| *p).ok_or("pad link")?;
        palmar = pad.mesh.nodes().iter().map(|p| pose.transform_point(p)[2]).fold(palmar, f64::min);
    }
    let mut scene = Scene::new();
    let palm_up = rotation_about_axis(&Vector3::x(), std::f64::consts::PI);
    let turned = rotation_about_axis(&Vector3::z(), std::f64::consts::PI) * palm_up;
    let height = 1.0;
    scene.add_hand("right", right.clone(), FingerControl::JointPd, 1.0, 1.0, Pose::new(palm_up, Vector3::new(0.06, 0.0, height)));
    scene.add_hand("left", left, FingerControl::JointPd, 1.0, 1.0, Pose::new(turned, Vector3::new(-0.06, 0.0, height)));
    let size = Vector3::new(0.5, 0.3, 0.001);
    let sheet_z = height - palmar + 0.5 * size[2] + 2e-4;
    scene.add_body(SceneBody {
        name: "sheet".into(),
        shape: BodyShape::Box(size),
        mass: 7850.0 * size.product(),
        pose: Pose::from_translation(Vector3::new(0.0, 0.0, sheet_z)),
        device: None,
        material: "steel".into(),
    });
    let mut sim = Simulation::new(&scene).map_err(|e| e.to_string())?;
    for name in ["right", "left"] {
        sim.place_hand(name, &q).map_err(|e| e.to_string())?;
    }
    let out = collect(warmup.max(1500), steps, |_, report| {
        sim.step_into(report);
        Ok(())
    })?;
    let (sheet, _) = sim.body_state("sheet").map_err(|e| e.to_string())?;
    if (sheet.translation[2] - sheet_z).abs() > 0.02 {
        return Err(format!("two-hands-sheet: the sheet did not stay on the hands (moved {:.3} m)", sheet.translation[2] - sheet_z));
    }
    let tets = 2 * pad_tets(&sim, &right);
    Ok(out.finish("two-hands-sheet".into(), tets))
}

/// The thesis's Table IV.6 case: an elastic ball (E = 10 MPa, ν = 0.49, the thesis's rubber) on
/// a rigid core resting on a plane; its mesh resolution and weight set how many nodes touch.
fn sphere_plane(steps: usize, warmup: usize) -> Result<Vec<SceneBench>, String> {
    let mut out = Vec::new();
    // (resolution, mass kg): chosen to press about 4, 6, 8 and 14 nodes onto the plane.
    for (resolution, mass) in [(6, 0.3), (10, 1.5), (8, 10.0), (10, 12.0)] {
        for mu in [0.0, 0.4] {
            let radius = 0.02;
            let mesh = TetMesh::sphere(radius, resolution).map_err(|e| e.to_string())?;
            let fixed: Vec<usize> = (0..mesh.nodes().len()).filter(|&v| mesh.nodes()[v].norm() < 0.6 * radius).collect();
            let material = Material { young: 1.0e7, poisson: 0.49 };
            let compliance = SurfaceCompliance::compute(&mesh, &material, Formulation::AverageNodalPressure, &fixed).map_err(|e| e.to_string())?;
            let weld = |name: &str, shape: Option<prehensa_sim::Shape>, inertia: Inertia| {
                MultiBody::new(
                    name,
                    vec![Body {
                        name: name.into(),
                        parent: None,
                        joint: Joint { name: format!("{name}_root"), kind: JointKind::Fixed, placement: Pose::identity() },
                        inertia,
                        geometries: shape
                            .into_iter()
                            .map(|shape| prehensa_sim::Geometry { name: format!("{name}_shape"), shape, pose: Pose::identity(), material: "steel".into() })
                            .collect(),
                    }],
                )
                .expect("one body is a tree")
            };
            let mut model = Model::new(
                vec![
                    ArticulationModel {
                        name: "plane".into(),
                        body: weld("plane", Some(prehensa_sim::Shape::HalfSpace), Inertia::zero()),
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
            )
            .map_err(|e| e.to_string())?;
            model.friction = FrictionTable::uniform(FrictionCoefficients::same(mu));
            let mut pad = PadModel::new("ball", 1, 0, "rubber", &mesh, &compliance);
            pad.damping_time = 0.01;
            model.add_pad(pad).map_err(|e| e.to_string())?;
            let zmin = mesh.nodes().iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
            // Slightly tilted so that friction has work to do.
            let start = Pose::from_xyz_rpy(Vector3::new(0.0, 0.0, -zmin), Vector3::new(0.05, 0.03, 0.0));
            let mut state = State::new(&model, &[Pose::identity(), start]);
            state.articulations[1].v[0] = 0.01;
            let c = collect(warmup.max(500), steps, |_, report| step_into(&model, &mut state, &Inputs::NONE, report).map_err(|e| e.to_string()))?;
            let pressing = (c.pressing as f64 / c.totals.len().max(1) as f64).round() as usize;
            out.push(c.finish(format!("sphere-plane/{pressing}/mu{mu}"), mesh.tets().len()));
        }
    }
    Ok(out)
}

/// Runs one named scene (`SCENES`) for `steps` timed steps.
pub fn run_scene(name: &str, hand: &Hand, steps: usize) -> Result<Vec<SceneBench>, String> {
    let warmup = (steps / 10).max(50);
    match name {
        "hand-free" => Ok(vec![hand_free(hand, steps, warmup)?]),
        "grasp-rigid" => Ok(vec![grasp(hand, false, steps, warmup)?]),
        "grasp-soft" => Ok(vec![grasp(hand, true, steps, warmup)?]),
        "two-hands-sheet" => Ok(vec![two_hands_sheet(steps, warmup)?]),
        "sphere-plane" => sphere_plane(steps, warmup),
        other => Err(format!("unknown bench scene '{other}' (available: {})", SCENES.join(", "))),
    }
}
