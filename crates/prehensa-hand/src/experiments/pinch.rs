//! Precision pinch (thesis §IV.4.5.2.3): two fingertip pulps squeeze an upright cylinder from
//! opposite sides with a set grip force `F` (a vertical two-finger pinch: the contact normals
//! stay horizontal whatever the cylinder does, friction alone carries its weight); once its support is withdrawn the cylinder is held when friction can carry
//! its weight, `2 μ F ≥ m g`, so the threshold is `μ* = m g / (2 F)`, and slips below it.
//!
//! Each finger is a free body carrying the hand model's index distal pad, held in place by a 6D
//! coupling that is stiff in every direction but the grip axis, along which the grip force pushes.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use prehensa_sim::coupling::{add_base_coupling, SpatialSpring};
use prehensa_sim::dynamics::Base;
use prehensa_sim::fem::FemError;
use prehensa_sim::friction::{FrictionCoefficients, FrictionTable};
use prehensa_sim::step::{step, Actuation, Inputs};
use prehensa_sim::world::{ArticulationModel, Model, ModelError, PadModel, State, StepOptions};
use prehensa_sim::{Geometry, Inertia, MultiBody, Pose, Shape};

use crate::anatomy::Finger;
use crate::hand::Hand;
use crate::pads::default_cache_dir;

/// Settings of the pinch.
#[derive(Clone, Debug, PartialEq)]
pub struct Pinch {
    /// Friction between pulp and cylinder (static = dynamic).
    pub mu: f64,
    /// Grip force of each finger, N.
    pub grip_force: f64,
    /// Cylinder mass, kg.
    pub mass: f64,
    /// Simulated time after the support is withdrawn, s.
    pub duration: f64,
    /// Cylinder radius, m.
    pub radius: f64,
    /// Time step, s.
    pub timestep: f64,
    /// Damping time of the pads, s.
    pub pad_damping_time: f64,
}

impl Default for Pinch {
    fn default() -> Self {
        Self { mu: 0.5, grip_force: 2.0, mass: 0.1, duration: 2.0, radius: 0.015, timestep: 1e-3, pad_damping_time: 0.01 }
    }
}

/// What the cylinder did.
#[derive(Clone, Debug, PartialEq)]
pub struct PinchResult {
    /// Whether the cylinder ended at rest between the fingers (relative speed below 1 mm/s).
    pub held: bool,
    /// How far it slid down relative to the fingers after release, m.
    pub slip: f64,
    /// Its speed relative to the fingers at the end, m/s.
    pub final_speed: f64,
    /// The closed-form threshold `m g / (2 F)`.
    pub threshold_mu: f64,
    /// Time since release of each sample, s.
    pub time: Vec<f64>,
    /// Relative slip at each sample, m.
    pub slip_history: Vec<f64>,
    /// Steps whose contact solve did not reach its tolerance.
    pub unconverged_steps: usize,
    /// Mean number of contacts while held or sliding.
    pub mean_contacts: f64,
}

/// A refused or failed pinch.
#[derive(Debug, thiserror::Error)]
pub enum PinchError {
    /// A setting out of range.
    #[error("pinch: {0}")]
    Setting(String),
    /// The pad could not be built.
    #[error(transparent)]
    Fem(#[from] FemError),
    /// The model could not be built.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The step refused its inputs.
    #[error(transparent)]
    Inputs(#[from] prehensa_sim::step::InputError),
}

const MATERIAL: &str = "pulp";
const OBJECT: &str = "object";

impl Pinch {
    /// Runs the pinch with the pulp of `hand`'s index finger.
    pub fn run(&self, hand: &Hand) -> Result<PinchResult, PinchError> {
        for (name, v) in [("mu", self.mu), ("grip_force", self.grip_force), ("mass", self.mass), ("duration", self.duration), ("radius", self.radius)] {
            if !(v.is_finite() && (v > 0.0 || (name == "mu" && v == 0.0))) {
                return Err(PinchError::Setting(format!("{name} must be positive and finite, got {v}")));
            }
        }
        let pads = hand.pads()?;
        let pulp_name = format!("{}_distal_pad", Finger::Index.name());
        let pulp = pads.iter().find(|p| p.name == pulp_name).ok_or_else(|| PinchError::Setting(format!("the hand has no '{pulp_name}'")))?;
        let (compliance, _) = pulp.compliance(&default_cache_dir())?;
        // Palmar is −z in the link frame: the lowest pulp point is where it first touches.
        let tip_z = pulp.mesh.nodes().iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
        let centre_x = {
            let (lo, hi) = pulp.mesh.nodes().iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[0]), b.max(p[0])));
            0.5 * (lo + hi)
        };
        let g = 9.81;
        let options = StepOptions { timestep: self.timestep, gravity: Vector3::new(0.0, 0.0, -g), ..Default::default() };
        // The cylinder stands along z; the fingers press along ±y, pulps facing each other.
        let half_length = 0.04;
        let r = self.radius;
        let m = self.mass;
        let across = m * (3.0 * r * r + 4.0 * half_length * half_length) / 12.0;
        let cyl_inertia = Inertia { mass: m, com: Vector3::zeros(), inertia: Matrix3::from_diagonal(&Vector3::new(across, across, 0.5 * m * r * r)) };
        // Our cylinders run along their frame's x: turn x into z.
        let upright = Pose::new(Matrix3::from_columns(&[Vector3::z(), Vector3::x(), Vector3::y()]), Vector3::zeros());
        let cylinder = MultiBody::single(
            OBJECT,
            cyl_inertia,
            vec![Geometry { name: "cylinder".into(), shape: Shape::Cylinder { radius: r, half_length }, pose: upright, material: OBJECT.into() }],
        );
        let finger_mass = 0.02;
        let finger_inertia = Inertia { mass: finger_mass, com: Vector3::zeros(), inertia: Matrix3::identity() * 2e-6 };
        // Link axes in the world: finger along +x; palmar (−z) towards the cylinder.
        let facing_plus_y = Matrix3::from_columns(&[Vector3::x(), Vector3::z(), -Vector3::y()]);
        let facing_minus_y = Matrix3::from_columns(&[Vector3::x(), -Vector3::z(), Vector3::y()]);
        let approach = 0.5e-3;
        let place = |rotation: Matrix3<f64>| {
            // Put the pulp's lowest point `approach` away from the cylinder surface, centred on it.
            let towards = rotation * -Vector3::z();
            let origin = -towards * (r + approach) - rotation * Vector3::new(centre_x, 0.0, tip_z);
            Pose::new(rotation, origin)
        };
        let fingers = [place(facing_plus_y), place(facing_minus_y)];
        let mut articulations = vec![ArticulationModel { name: OBJECT.into(), body: cylinder, base: Base::Free, joint_damping: vec![] }];
        for k in 0..2 {
            articulations.push(ArticulationModel {
                name: format!("finger{k}"),
                body: MultiBody::single(&format!("finger{k}"), finger_inertia, vec![]),
                base: Base::Free,
                joint_damping: vec![],
            });
        }
        let mut model = Model::new(articulations, options)?;
        model.friction = FrictionTable::uniform(FrictionCoefficients::same(0.0));
        model.friction.set(MATERIAL, OBJECT, FrictionCoefficients::same(self.mu)).map_err(|e| PinchError::Setting(e.to_string()))?;
        for k in 0..2 {
            let mut pad = PadModel::new(&format!("finger{k}_pulp"), 1 + k, 0, MATERIAL, &pulp.mesh, &compliance);
            pad.damping_time = self.pad_damping_time;
            model.add_pad(pad)?;
        }
        let mut state = State::new(&model, &[Pose::identity(), fingers[0], fingers[1]]);
        // The fingers' coupling: stiff laterally, vertically and in rotation; free along the
        // grip axis (link z), where only damping acts.
        let k_t = 2.0e3;
        let spring = SpatialSpring {
            k_translation: Matrix3::from_diagonal(&Vector3::new(k_t, k_t, 0.0)),
            k_orientation: Matrix3::identity() * 5.0,
            k_coupling: Matrix3::zeros(),
            damping: Matrix6::from_diagonal(&Vector6::new(20.0, 20.0, 5.0, 0.05, 0.05, 0.05)),
        };
        let settle = 0.3;
        let steps_settle = (settle / self.timestep).round() as usize;
        let steps = steps_settle + (self.duration / self.timestep).round() as usize;
        let mut time = Vec::new();
        let mut slip_history = Vec::new();
        let mut unconverged_steps = 0;
        let mut contact_count = 0usize;
        let mut start_offset = None;
        let mut last_offsets = Vec::new();
        for n in 0..steps {
            let mut actuation = Vec::with_capacity(3);
            let cyl = &state.articulations[0];
            let mut object = Actuation::zero(6);
            // The support: the cylinder's weight, held until the grip has built up, then withdrawn
            // over 0.1 s (a sudden release would load the contacts dynamically, up to twice).
            let release = ((n as f64 - steps_settle as f64) * self.timestep / 0.1).clamp(0.0, 1.0);
            if release < 1.0 {
                let up = cyl.base_pose.rotation.transpose() * Vector3::new(0.0, 0.0, (1.0 - release) * m * g);
                object.force.fixed_rows_mut::<3>(0).copy_from(&up);
            }
            actuation.push(object);
            for (k, finger) in fingers.iter().enumerate() {
                let st = &state.articulations[1 + k];
                let mut a = Actuation::zero(6);
                let twist = Vector6::from_fn(|i, _| st.v[i]);
                add_base_coupling(&spring, &st.base_pose, &twist, finger, &Vector6::zeros(), &mut a);
                // Grip force towards the cylinder (palmar, −z of the link), and the finger's weight.
                let ramp = (n as f64 * self.timestep / (0.5 * settle)).min(1.0);
                let weight = st.base_pose.rotation.transpose() * Vector3::new(0.0, 0.0, finger_mass * g);
                a.force[2] -= ramp * self.grip_force;
                for i in 0..3 {
                    a.force[i] += weight[i];
                }
                actuation.push(a);
            }
            let report = step(&model, &mut state, &Inputs { actuation: &actuation })?;
            if !report.solver.converged {
                unconverged_steps += 1;
            }
            if n >= steps_settle {
                contact_count += report.contacts.iter().filter(|c| c.force > 0.0).count();
                let fingers_z = 0.5 * (state.articulations[1].base_pose.translation[2] + state.articulations[2].base_pose.translation[2]);
                let offset = fingers_z - state.articulations[0].base_pose.translation[2];
                let start = *start_offset.get_or_insert(offset);
                time.push((n + 1 - steps_settle) as f64 * self.timestep);
                slip_history.push(offset - start);
                last_offsets.push(offset);
            }
        }
        let slip = slip_history.last().copied().unwrap_or(0.0);
        // Relative speed over the last 50 ms.
        let window = 50.min(last_offsets.len().saturating_sub(1)).max(1);
        let final_speed = if last_offsets.len() > window {
            (last_offsets[last_offsets.len() - 1] - last_offsets[last_offsets.len() - 1 - window]).abs() / (window as f64 * self.timestep)
        } else {
            0.0
        };
        let in_contact = contact_count > 0;
        let held = in_contact && final_speed < 1e-3 && slip < 0.5 * half_length;
        Ok(PinchResult {
            held,
            slip,
            final_speed,
            threshold_mu: m * g / (2.0 * self.grip_force),
            time,
            slip_history,
            unconverged_steps,
            mean_contacts: contact_count as f64 / (steps - steps_settle).max(1) as f64,
        })
    }
}
