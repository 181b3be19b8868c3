//! Power grasp (thesis §IV.4.5): the whole padded hand, palm down, closes on a cylinder lying on
//! two end supports, lifts it, holds it, then opens and drops it back onto the supports.
//!
//! Phases: close (joint targets ramp to a wrapping posture beyond contact, so the joint couplings
//! squeeze), lift (the palm target rises), hold (the hand stays still; the cylinder's drift in the
//! palm frame, the pads' penetration and the contact count are measured), open and drop.

use nalgebra::{Matrix3, Vector3};
use prehensa_sim::step::ContactStatus;
use prehensa_sim::{Pose, Shape};

use crate::controllers::FingerControl;
use crate::hand::Hand;
use crate::scene::{BodyShape, Scene, SceneBody, SceneFixed};
use crate::simulation::{Simulation, SimulationError};

/// Settings of the power grasp.
#[derive(Clone, Debug, PartialEq)]
pub struct PowerGrasp {
    /// Cylinder mass, kg.
    pub mass: f64,
    /// Cylinder radius and length, m.
    pub radius: f64,
    /// Cylinder length, m.
    pub length: f64,
    /// Friction skin–cylinder (static, dynamic); `None`: the bundled skin–steel values.
    pub mu: Option<(f64, f64)>,
    /// Holding time, s.
    pub duration: f64,
    /// Factor on the joint couplings' designed gains (grip strength).
    pub gain_scale: f64,
    /// Time step, s.
    pub timestep: f64,
    /// Whether the hand has its soft pads (otherwise bone capsules and the palm box only).
    pub pads: bool,
}

impl Default for PowerGrasp {
    fn default() -> Self {
        Self { mass: 0.3, radius: 0.02, length: 0.16, mu: None, duration: 10.0, gain_scale: 1.0, timestep: 1e-3, pads: true }
    }
}

/// What happened.
#[derive(Clone, Debug, PartialEq)]
pub struct PowerGraspResult {
    /// Whether the cylinder was lifted and stayed in the hand during the hold.
    pub held: bool,
    /// Largest distance of the cylinder from where it was in the palm frame at the start of the hold, m.
    pub drift: f64,
    /// Largest penetration of a contact during the hold, m.
    pub max_penetration: f64,
    /// Mean number of pressing contacts during the hold.
    pub mean_contacts: f64,
    /// How far the cylinder fell (in the world) after the hand opened, m.
    pub drop: f64,
    /// Whether it fell back onto the supports.
    pub dropped: bool,
    /// Steps whose contact solve did not reach its tolerance, during the hold.
    pub unconverged_steps: usize,
    /// Median wall-clock time of one step during the hold, s.
    pub median_step_s: f64,
    /// Largest spread (max − min) of the total grip force over the last second of the hold, N.
    pub force_jitter: f64,
    /// Mean total normal force during the last second of the hold, N.
    pub grip_force: f64,
}

/// How high the hand lifts the cylinder, m.
const LIFT: f64 = 0.05;

fn mix(a: &[f64], b: &[f64], s: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect()
}

/// The thumb held extended and abducted, out of the cylinder's way (it lies beyond its end).
const THUMB_OPEN_DEG: [f64; 4] = [0.0, -25.0, 10.0, 0.0];

/// The hand open, thumb extended, radians.
fn open_posture(hand: &Hand) -> Vec<f64> {
    let mut q = [0.0; 20];
    for (i, d) in THUMB_OPEN_DEG.iter().enumerate() {
        q[i] = d.to_radians();
    }
    q.iter().zip(hand.joint_limits()).map(|(t, (lo, hi))| t.clamp(lo, hi)).collect()
}

/// The wrapping posture, radians: fingers MCP 80°, PIP 100°, DIP 60° (beyond contact, so the
/// joint couplings squeeze); the thumb stays extended.
fn grasp_posture(hand: &Hand) -> Vec<f64> {
    let deg = |d: f64| d.to_radians();
    let t = THUMB_OPEN_DEG;
    let targets = [
        // thumb: cmc_abd, cmc_flex, mcp, ip
        deg(t[0]),
        deg(t[1]),
        deg(t[2]),
        deg(t[3]),
        // index, middle, ring, little: mcp_abd, mcp_flex, pip, dip
        0.0,
        deg(80.0),
        deg(100.0),
        deg(60.0),
        0.0,
        deg(80.0),
        deg(100.0),
        deg(60.0),
        0.0,
        deg(80.0),
        deg(100.0),
        deg(60.0),
        0.0,
        deg(80.0),
        deg(100.0),
        deg(60.0),
    ];
    targets.iter().zip(hand.joint_limits()).map(|(t, (lo, hi))| t.clamp(lo, hi)).collect()
}

impl PowerGrasp {
    /// The scene: the hand palm down with the cylinder (axis across the fingers) under its palm
    /// pads, resting on two supports beyond the hand's width.
    pub fn scene(&self, hand: &Hand) -> Result<Scene, SimulationError> {
        self.check()?;
        let mut scene = Scene { timestep: self.timestep, ..Scene::new() };
        let palm = Pose::from_translation(Vector3::new(0.0, 0.0, 0.3));
        scene.add_hand("hand", hand.clone(), FingerControl::JointPd, self.gain_scale, self.gain_scale, palm);
        scene.hands[0].pads = self.pads;
        let spec = hand.spec();
        // Under the palm's lowest pad, 0.5 mm below it, between the thenar pad and the knuckles.
        let lowest = spec.pads.palm.iter().map(|p| p.centre[2] - p.semi_axes[2]).fold(-0.5 * spec.palm.thickness, f64::min);
        let centre = palm.transform_point(&Vector3::new(0.25 * spec.palm.length, 0.0, lowest - 0.0005 - self.radius));
        let across = Matrix3::from_columns(&[Vector3::y(), -Vector3::x(), Vector3::z()]);
        scene.add_body(SceneBody {
            name: "cylinder".into(),
            shape: BodyShape::Cylinder(self.radius, self.length),
            mass: self.mass,
            pose: Pose::new(across, centre),
            device: None,
            material: "steel".into(),
        });
        // Two V-less cradles at the ends, beyond the hand's width: a support under each end and a
        // stop behind it (the closing fingers push the cylinder towards the wrist), both below
        // the cylinder's axis so that the lift clears them.
        let support = Vector3::new(0.08, 0.015, 0.02);
        let stop = Vector3::new(0.01, 0.015, self.radius);
        for (name, side) in [("left", 1.0), ("right", -1.0)] {
            let y = side * (0.5 * self.length - 0.5 * support[1]);
            let at = Vector3::new(centre[0], y, centre[2] - self.radius - 0.5 * support[2]);
            scene.add_fixed(SceneFixed {
                name: format!("support_{name}"),
                shape: Shape::Box { half_extents: support * 0.5 },
                pose: Pose::from_translation(at),
                material: "steel".into(),
            });
            let at = Vector3::new(centre[0] - self.radius - 0.5 * stop[0] - 2e-4, y, centre[2] - 0.5 * stop[2]);
            scene.add_fixed(SceneFixed {
                name: format!("stop_{name}"),
                shape: Shape::Box { half_extents: stop * 0.5 },
                pose: Pose::from_translation(at),
                material: "steel".into(),
            });
        }
        if let Some((s, d)) = self.mu {
            scene
                .friction
                .set("skin", "steel", prehensa_sim::friction::FrictionCoefficients { static_mu: s, dynamic_mu: d })
                .map_err(|e| SimulationError::Setting(format!("power grasp: mu: {e}")))?;
        }
        Ok(scene)
    }

    /// Refuses settings out of range, naming them.
    fn check(&self) -> Result<(), SimulationError> {
        for (name, v) in [("mass", self.mass), ("radius", self.radius), ("length", self.length), ("duration", self.duration), ("gain_scale", self.gain_scale)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(SimulationError::Setting(format!("power grasp: {name} must be positive and finite, got {v}")));
            }
        }
        if !(1e-4..=1e-2).contains(&self.timestep) {
            return Err(SimulationError::Setting(format!("power grasp: timestep {} s is outside 1e-4 … 1e-2 s", self.timestep)));
        }
        Ok(())
    }

    /// The simulation after the close and lift phases: the cylinder in the hand, ready to hold
    /// (the benchmark scenes `grasp-soft` and `grasp-rigid` start here).
    pub fn grasped(&self, hand: &Hand) -> Result<(Scene, Simulation), SimulationError> {
        let scene = self.scene(hand)?;
        let mut sim = Simulation::new(&scene)?;
        let h = self.timestep;
        let steps = |t: f64| (t / h).round() as usize;
        let posture = grasp_posture(hand);
        let rest = open_posture(hand);
        sim.place_hand("hand", &rest)?;
        let palm0 = scene.hands[0].palm_pose;
        // Close (0.6 s, then 0.2 s to settle).
        for k in 0..steps(0.8) {
            let s = (k as f64 * h / 0.6).min(1.0);
            sim.set_hand_target("hand", None, None, Some(&mix(&rest, &posture, s)), None)?;
            sim.step();
        }
        // Lift (0.5 s, then 0.3 s to settle).
        for k in 0..steps(0.8) {
            let s = (k as f64 * h / 0.5).min(1.0);
            let s = s * s * (3.0 - 2.0 * s);
            let pose = Pose::new(palm0.rotation, palm0.translation + Vector3::new(0.0, 0.0, LIFT * s));
            sim.set_hand_target("hand", Some(pose), None, None, None)?;
            sim.step();
        }
        Ok((scene, sim))
    }

    /// Runs the four phases.
    pub fn run(&self, hand: &Hand) -> Result<PowerGraspResult, SimulationError> {
        let (scene, mut sim) = self.grasped(hand)?;
        let h = self.timestep;
        let steps = |t: f64| (t / h).round() as usize;
        let posture = grasp_posture(hand);
        let rest = open_posture(hand);
        // Hold.
        let in_palm = |sim: &Simulation| -> Vector3<f64> {
            let palm = sim.hand_state("hand").expect("the hand exists").palm_pose;
            let (cyl, _) = sim.body_state("cylinder").expect("the cylinder exists");
            palm.inverse().transform_point(&cyl.translation)
        };
        let start = in_palm(&sim);
        let lifted = sim.body_state("cylinder")?.0.translation[2] > scene.bodies[0].pose.translation[2] + 0.5 * LIFT;
        let mut drift: f64 = 0.0;
        let mut max_penetration: f64 = 0.0;
        let mut contacts = 0usize;
        let mut unconverged_steps = 0;
        let mut times = Vec::new();
        let mut forces = Vec::new();
        let hold = steps(self.duration);
        for k in 0..hold {
            let report = sim.step();
            times.push(report.stages.iter().map(|(_, t)| t).sum::<f64>());
            drift = drift.max((in_palm(&sim) - start).norm());
            let pressing = report.contacts.iter().filter(|c| c.status != ContactStatus::Open);
            let mut n = 0;
            let mut total = 0.0;
            for c in pressing {
                n += 1;
                total += c.force;
                max_penetration = max_penetration.max(-c.gap);
            }
            contacts += n;
            if !report.solver.converged {
                unconverged_steps += 1;
            }
            if k + steps(1.0) >= hold {
                forces.push(total);
            }
        }
        let held = lifted && drift < 0.01;
        // Open (0.3 s) and let it fall (0.7 s).
        let z_before = sim.body_state("cylinder")?.0.translation[2];
        for k in 0..steps(1.0) {
            let s = (k as f64 * h / 0.3).min(1.0);
            sim.set_hand_target("hand", None, None, Some(&mix(&posture, &rest, s)), None)?;
            sim.step();
        }
        let z_after = sim.body_state("cylinder")?.0.translation[2];
        let drop = z_before - z_after;
        let grip_force = forces.iter().sum::<f64>() / forces.len().max(1) as f64;
        let force_jitter = forces.iter().copied().fold(f64::NEG_INFINITY, f64::max) - forces.iter().copied().fold(f64::INFINITY, f64::min);
        Ok(PowerGraspResult {
            held,
            drift,
            max_penetration,
            mean_contacts: contacts as f64 / hold.max(1) as f64,
            drop,
            dropped: drop > 0.5 * LIFT,
            unconverged_steps,
            median_step_s: prehensa_sim::stats::median(&mut times),
            force_jitter: if forces.is_empty() { 0.0 } else { force_jitter },
            grip_force,
        })
    }
}
