//! Finger flexion (thesis Fig. IV.104): one finger of the padded hand closes towards full flexion
//! until its own pads press on each other (the phalangeal pads across the PIP and DIP joints,
//! the proximal pad against the palm's metacarpal pad) and deform; the rest of the hand stays
//! open. Shows pad–pad contact between links of one chain: the pads, not the joint limits, stop
//! the finger.

use nalgebra::Vector3;
use prehensa_sim::step::ContactStatus;
use prehensa_sim::Pose;

use crate::anatomy::{dof_index, Finger};
use crate::controllers::FingerControl;
use crate::grasp_forces::{finger_forces, ForceSum};
use crate::hand::Hand;
use crate::scene::Scene;
use crate::simulation::{Simulation, SimulationError};

/// What the flexing finger did.
#[derive(Clone, Debug, PartialEq)]
pub struct FingerFlexionResult {
    /// Pad–pad contacts carrying force at the end, between pads of the flexing finger (or it and the palm).
    pub pad_contacts: usize,
    /// Total normal force of those contacts, N.
    pub pad_force: f64,
    /// Pad–pad contacts carrying force with the finger straight (should be none).
    pub contacts_at_rest: usize,
    /// Final flexion angles of the finger (MCP, PIP, DIP), radians.
    pub angles: [f64; 3],
    /// Their targets, radians.
    pub targets: [f64; 3],
    /// Largest pad surface displacement at the end, m.
    pub max_deformation: f64,
    /// Steps whose solve did not converge.
    pub unconverged_steps: usize,
    /// Steps rolled back.
    pub fallbacks: usize,
    /// Contact forces per finger (and palm) at the end.
    pub finger_forces: Vec<ForceSum>,
}

/// Closes `finger` (not the thumb) over `duration` s to 95 % of its flexion limits and holds 0.5 s.
pub fn finger_flexion(hand: &Hand, finger: Finger, duration: f64) -> Result<FingerFlexionResult, SimulationError> {
    if finger == Finger::Thumb {
        return Err(SimulationError::Setting("finger flexion: expected index, middle, ring or little (the thumb has no MCP–PIP–DIP chain)".into()));
    }
    if !(duration > 0.0 && duration.is_finite()) {
        return Err(SimulationError::Setting(format!("finger flexion: duration must be positive, got {duration} s")));
    }
    let mut scene = Scene::new();
    scene.add_hand("hand", hand.clone(), FingerControl::JointPd, 1.0, 1.0, Pose::from_translation(Vector3::new(0.0, 0.0, 1.0)));
    scene.gravity = Vector3::zeros();
    let mut sim = Simulation::new(&scene)?;
    let limits = hand.joint_limits();
    let rest: Vec<f64> = limits.iter().map(|(lo, hi)| 0.0_f64.clamp(*lo, *hi)).collect();
    sim.place_hand("hand", &rest)?;
    // Joint slots of a finger: abduction, then MCP, PIP and DIP flexion.
    let joints: Vec<usize> = (1..4).map(|k| dof_index(finger, k)).collect();
    let mut target = rest.clone();
    for &j in &joints {
        target[j] = 0.95 * limits[j].1;
    }
    let pad_pressing = |sim: &Simulation, r: &prehensa_sim::step::StepReport| -> (usize, f64) {
        let m = sim.model();
        let ours = |p: usize| m.pads[p].name.contains(finger.name()) || m.pads[p].name.contains("metacarpal_pad");
        r.contacts
            .iter()
            .filter(|c| c.status != ContactStatus::Open && c.other_pad.is_some_and(|(b, _)| ours(b)) && c.pad.is_some_and(|(a, _)| ours(a)))
            .fold((0, 0.0), |(n, f), c| (n + 1, f + c.force))
    };
    let first = sim.step();
    let (contacts_at_rest, _) = pad_pressing(&sim, &first);
    let h = scene.timestep;
    let steps = ((duration + 0.5) / h).round() as usize;
    let mut unconverged_steps = 0;
    let mut fallbacks = 0;
    let mut last = first;
    for k in 0..steps {
        let s = ((k as f64 * h) / duration).min(1.0);
        let q: Vec<f64> = rest.iter().zip(&target).map(|(a, b)| a + s * (b - a)).collect();
        sim.set_hand_target("hand", None, None, Some(&q), None)?;
        last = sim.step();
        unconverged_steps += usize::from(!last.solver.converged);
        fallbacks += last.fallbacks.len();
    }
    let (pad_contacts, pad_force) = pad_pressing(&sim, &last);
    let q = sim.hand_state("hand")?.q;
    let max_deformation = sim.pad_displacements().iter().flat_map(|p| p.iter()).map(|d| d.norm()).fold(0.0, f64::max);
    Ok(FingerFlexionResult {
        pad_contacts,
        pad_force,
        contacts_at_rest,
        angles: [q[joints[0]], q[joints[1]], q[joints[2]]],
        targets: [target[joints[0]], target[joints[1]], target[joints[2]]],
        max_deformation,
        unconverged_steps,
        fallbacks,
        finger_forces: finger_forces(sim.model(), &last),
    })
}
