//! The benchmark scenes `prehensa bench` times step by step (single thread, after a warm-up):
//! `hand-free` (the padded hand tracking a fast motion, touching nothing), `grasp-rigid` (power
//! grasp of a cylinder with bone capsules only), `grasp-soft` (the same with every pad),
//! `two-hands-sheet` (both padded hands, palms up, carrying a 1 mm × 500 mm × 300 mm steel sheet
//! on their fingertips and thumbs), and the engine's own `sphere-plane`
//! ([`prehensa_sim::benchmarks`], whose collector every scene uses).

use nalgebra::{Vector3, Vector6};
use prehensa_sim::benchmarks::{collect, sphere_plane, BenchError as EngineBenchError};
pub use prehensa_sim::benchmarks::{SceneBench, ALLOCATION_COUNTER};
use prehensa_sim::Pose;

use crate::controllers::FingerControl;
use crate::experiments::power_grasp::PowerGrasp;
use crate::hand::Hand;
use crate::hand::HandError;
use crate::scene::Scene;
use crate::simulation::{Simulation, SimulationError};

/// Why a scene could not be run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// No scene of that name.
    #[error("unknown bench scene '{0}' (available: {available})", available = SCENES.join(", "))]
    UnknownScene(String),
    /// The scene's simulation failed.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// The hand could not be built.
    #[error(transparent)]
    Hand(#[from] HandError),
    /// An engine scene failed.
    #[error(transparent)]
    Engine(#[from] EngineBenchError),
    /// A pad's mesh could not be built.
    #[error(transparent)]
    Fem(#[from] prehensa_sim::fem::FemError),
    /// A pad names a link the hand's kinematics do not list.
    #[error("the hand has no link '{0}' for its pad")]
    MissingLink(String),
    /// The two hands let the sheet fall.
    #[error("two-hands-sheet: the sheet did not stay on the hands (moved {0:.3} m)")]
    SheetDropped(f64),
}

/// Names `run_scene` knows.
pub const SCENES: [&str; 5] = ["hand-free", "grasp-rigid", "grasp-soft", "two-hands-sheet", "sphere-plane"];

fn pad_tets(sim: &Simulation, hand: &Hand) -> usize {
    if sim.model().pads.is_empty() {
        return 0;
    }
    hand.pads().map(|p| p.iter().map(|p| p.mesh.tets().len()).sum()).unwrap_or(0)
}

/// The padded hand tracking a fast motion (palm ±5 cm at 2 Hz with ±30° rotation, fingers
/// flexing from rest to 35 % of their range) with nothing to touch.
fn hand_free(hand: &Hand, steps: usize, warmup: usize) -> Result<SceneBench, BenchError> {
    let mut scene = Scene::new();
    let palm0 = Pose::from_translation(Vector3::new(0.0, 0.0, 1.0));
    scene.add_hand("hand", hand.clone(), FingerControl::JointPd, 1.0, 1.0, palm0);
    let mut sim = Simulation::new(&scene)?;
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
        sim.set_hand_target("hand", Some(pose), Some(twist), Some(&q), None)?;
        sim.step_into(report);
        Ok::<(), BenchError>(())
    })?;
    let tets = pad_tets(&sim, hand);
    Ok(out.finish("hand-free".into(), tets))
}

/// The power grasp, timed while holding.
fn grasp(hand: &Hand, pads: bool, steps: usize, warmup: usize) -> Result<SceneBench, BenchError> {
    let experiment = PowerGrasp { pads, ..Default::default() };
    let (_, mut sim) = experiment.grasped(hand)?;
    let out = collect(warmup, steps, |_, report| {
        sim.step_into(report);
        Ok::<(), BenchError>(())
    })?;
    let tets = pad_tets(&sim, hand);
    Ok(out.finish(if pads { "grasp-soft" } else { "grasp-rigid" }.into(), tets))
}

/// Both padded hands palm up, 12 cm apart, fingers pointing outwards and raised 22° at the
/// knuckles, thumbs extended, carrying a 1 × 500 × 300 mm steel sheet (1.18 kg) on their pulps;
/// timed once it has settled.
fn two_hands_sheet(steps: usize, warmup: usize) -> Result<SceneBench, BenchError> {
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
    let links = right.forward_kinematics(&q)?;
    let mut palmar: f64 = 0.0;
    for pad in right.pads()? {
        let pose = links.iter().find(|(n, _)| *n == pad.link).map(|(_, p)| *p).ok_or_else(|| BenchError::MissingLink(pad.link.to_string()))?;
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
    let mut sim = Simulation::new(&scene)?;
    for name in ["right", "left"] {
        sim.place_hand(name, &q)?;
    }
    let out = collect(warmup.max(1500), steps, |_, report| {
        sim.step_into(report);
        Ok::<(), BenchError>(())
    })?;
    let (sheet, _) = sim.body_state("sheet")?;
    if (sheet.translation[2] - sheet_z).abs() > 0.02 {
        return Err(BenchError::SheetDropped(sheet.translation[2] - sheet_z));
    }
    let tets = 2 * pad_tets(&sim, &right);
    Ok(out.finish("two-hands-sheet".into(), tets))
}

/// Runs one named scene (`SCENES`) for `steps` timed steps.
pub fn run_scene(name: &str, hand: &Hand, steps: usize) -> Result<Vec<SceneBench>, BenchError> {
    let warmup = (steps / 10).max(50);
    match name {
        "hand-free" => Ok(vec![hand_free(hand, steps, warmup)?]),
        "grasp-rigid" => Ok(vec![grasp(hand, false, steps, warmup)?]),
        "grasp-soft" => Ok(vec![grasp(hand, true, steps, warmup)?]),
        "two-hands-sheet" => Ok(vec![two_hands_sheet(steps, warmup)?]),
        "sphere-plane" => Ok(sphere_plane(steps, warmup)?),
        other => Err(BenchError::UnknownScene(other.into())),
    }
}
