//! A built hand: its spec, side and multibody, with kinematics in the palm frame.

use std::path::Path;

use nalgebra::{DMatrix, DVector, Vector3};
use prehensa_sim::dynamics::{self, Base};
use prehensa_sim::ik::{solve_ik, IkOptions, PointTarget};
use prehensa_sim::kinematics::{forward_kinematics_into, point_jacobian, KinematicsState};
use prehensa_sim::{MultiBody, Pose};
use thiserror::Error;

use crate::anatomy::{dof_index, tip_name, Finger, Side, FINGER_DOF};
use crate::anthropometry::{hand_from_length, hand_from_percentile, AnthropometryError, Sex};
use crate::build::build_multibody;
use crate::couplings::{apply_couplings, equality_couplings};
use crate::model_file::{load_hand_spec, parse_hand_spec};
use crate::spec::HandSpec;
use prehensa_sim::config::ConfigError;

/// The bundled default model (Table III.2 limits, Table III.3 lengths).
pub const DEFAULT_MODEL_TOML: &str = include_str!("../../../models/hand-default.toml");
/// The bundled default model's path in the repository, for messages.
pub const DEFAULT_MODEL_PATH: &str = "models/hand-default.toml";

/// Why a hand could not be made or queried.
#[derive(Debug, Error)]
pub enum HandError {
    /// The model file is unusable.
    #[error(transparent)]
    ModelFile(#[from] ConfigError),
    /// Anthropometry was asked for something out of range.
    #[error(transparent)]
    Anthropometry(#[from] AnthropometryError),
    /// A joint vector of the wrong size or with non-finite values.
    #[error("joint vector: expected {expected} finite angles in radians, got {got}")]
    JointVector {
        /// Expected length.
        expected: usize,
        /// What was given.
        got: String,
    },
    /// A link name the hand does not have.
    #[error("unknown link '{0}'")]
    UnknownLink(String),
}

/// Result of fingertip inverse kinematics.
#[derive(Clone, Debug)]
pub struct HandIkResult {
    /// The 20 joint angles, radians, within limits.
    pub q: Vec<f64>,
    /// Remaining distance of each fingertip to its target, metres.
    pub errors: [f64; 5],
    /// Whether every fingertip is within tolerance.
    pub converged: bool,
}

/// One hand, ready for kinematics.
#[derive(Clone, Debug)]
pub struct Hand {
    spec: HandSpec,
    side: Side,
    body: MultiBody,
    tips: [usize; 5],
}

impl Hand {
    /// Builds the hand of `spec` for `side`.
    pub fn from_spec(spec: HandSpec, side: Side) -> Hand {
        let body = build_multibody(&spec, side);
        let tips = Finger::ALL.map(|f| body.body_index(&tip_name(f)).expect("every finger has a tip"));
        Hand { spec, side, body, tips }
    }

    /// The bundled default hand (Table III.3 lengths).
    pub fn default_hand(side: Side) -> Hand {
        let spec = parse_hand_spec(DEFAULT_MODEL_TOML, DEFAULT_MODEL_PATH).expect("the bundled model file is valid");
        Hand::from_spec(spec, side)
    }

    /// Loads a model file; the side is the file's own unless `side` overrides it.
    pub fn load(path: &Path, side: Option<Side>) -> Result<Hand, HandError> {
        let spec = load_hand_spec(path)?;
        let side = side.unwrap_or(spec.side);
        Ok(Hand::from_spec(spec, side))
    }

    /// A hand of the given length (metres), or of a sex and percentile.
    pub fn from_anthropometry(side: Side, hand_length: Option<f64>, sex_percentile: Option<(Sex, f64)>) -> Result<Hand, HandError> {
        let spec = match (hand_length, sex_percentile) {
            (Some(l), _) => hand_from_length(l)?,
            (None, Some((sex, p))) => hand_from_percentile(sex, p)?,
            (None, None) => hand_from_percentile(Sex::Male, 50.0)?,
        };
        Ok(Hand::from_spec(spec, side))
    }

    /// The specification it was built from.
    pub fn spec(&self) -> &HandSpec {
        &self.spec
    }

    /// Which side.
    pub fn side(&self) -> Side {
        self.side
    }

    /// The multibody (palm fixed at the root).
    pub fn multibody(&self) -> &MultiBody {
        &self.body
    }

    /// The 20 joint names in joint-vector order.
    pub fn joint_names(&self) -> Vec<String> {
        self.body.joint_names().into_iter().map(String::from).collect()
    }

    /// The 20 `(lower, upper)` limits, radians.
    pub fn joint_limits(&self) -> Vec<(f64, f64)> {
        self.body.joint_limits()
    }

    /// Names of every link (body), root first.
    pub fn link_names(&self) -> Vec<String> {
        self.body.bodies().iter().map(|b| b.name.clone()).collect()
    }

    fn check_q(&self, q: &[f64]) -> Result<(), HandError> {
        if q.len() != FINGER_DOF || !q.iter().all(|v| v.is_finite()) {
            return Err(HandError::JointVector { expected: FINGER_DOF, got: format!("{} values {:?}", q.len(), q) });
        }
        Ok(())
    }

    fn kinematics(&self, q: &[f64]) -> Result<KinematicsState, HandError> {
        self.check_q(q)?;
        let mut st = KinematicsState::new(&self.body);
        forward_kinematics_into(&self.body, q, &mut st);
        Ok(st)
    }

    /// Pose of every link in the palm frame.
    pub fn forward_kinematics(&self, q: &[f64]) -> Result<Vec<(String, Pose)>, HandError> {
        let st = self.kinematics(q)?;
        Ok(self.body.bodies().iter().zip(st.poses).map(|(b, p)| (b.name.clone(), p)).collect())
    }

    /// 6×20 Jacobian of a link origin, rows `[linear; angular]`, palm axes (LOCAL_WORLD_ALIGNED).
    pub fn jacobian(&self, q: &[f64], link: &str) -> Result<DMatrix<f64>, HandError> {
        let body = self.body.body_index(link).ok_or_else(|| HandError::UnknownLink(link.into()))?;
        let st = self.kinematics(q)?;
        Ok(point_jacobian(&self.body, &st, body, &Vector3::zeros()))
    }

    /// Fingertip positions in the palm frame, thumb to little, metres.
    pub fn fingertip_positions(&self, q: &[f64]) -> Result<[Vector3<f64>; 5], HandError> {
        let st = self.kinematics(q)?;
        Ok(self.tips.map(|t| st.poses[t].translation))
    }

    /// Joint angles that bring each fingertip to its target (palm frame, metres), within limits;
    /// with `couplings`, the thesis's coupled posture (Eq. III-55) is kept and targets are
    /// reached in the least-squares sense. Each finger is solved on its own chain.
    pub fn inverse_kinematics(&self, targets: &[Vector3<f64>; 5], q0: &[f64], couplings: bool, tolerance: f64) -> Result<HandIkResult, HandError> {
        self.check_q(q0)?;
        let limits = self.joint_limits();
        let all_couplings = if couplings { equality_couplings() } else { Vec::new() };
        // Restarts: mid-range, then fractions of each range, for chains whose first start ends on
        // a limit-bound local minimum.
        let restarts: Vec<Vec<f64>> =
            [0.5, 0.2, 0.8, 0.35, 0.65, 0.05, 0.95].iter().map(|t| limits.iter().map(|(lo, hi)| lo + t * (hi - lo)).collect()).collect();
        let options = IkOptions { tolerance, restarts, ..Default::default() };
        let mut q = q0.to_vec();
        let mut errors = [0.0; 5];
        for finger in Finger::ALL {
            if !targets[finger.index()].iter().all(|v| v.is_finite()) {
                return Err(HandError::JointVector { expected: 15, got: format!("non-finite target for {}", finger.name()) });
            }
            let own: Vec<_> = all_couplings.iter().copied().filter(|c| (dof_index(finger, 0)..dof_index(finger, 4)).contains(&c.dof)).collect();
            let target = PointTarget { body: self.tips[finger.index()], point: Vector3::zeros(), target: targets[finger.index()] };
            let r = solve_ik(&self.body, &[target], &q, &own, &options);
            for k in 0..4 {
                q[dof_index(finger, k)] = r.q[dof_index(finger, k)];
            }
            errors[finger.index()] = r.max_error;
        }
        Ok(HandIkResult { q, errors, converged: errors.iter().all(|e| *e <= tolerance) })
    }

    /// 20×20 joint-space mass matrix with the palm fixed, kg·m².
    pub fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>, HandError> {
        self.check_q(q)?;
        Ok(dynamics::mass_matrix(&self.body, Base::Fixed, q))
    }

    /// Bias torques `C(q, v) v + g(q)` with the palm fixed; gravity in the palm frame, m/s².
    pub fn bias_forces(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>) -> Result<DVector<f64>, HandError> {
        self.check_q(q)?;
        self.check_q(v)?;
        Ok(dynamics::bias_forces(&self.body, Base::Fixed, &Pose::identity(), q, v, gravity))
    }

    /// Joint accelerations under torques `tau` with the palm fixed (no damping or limits).
    pub fn forward_dynamics(&self, q: &[f64], v: &[f64], tau: &[f64], gravity: &Vector3<f64>) -> Result<DVector<f64>, HandError> {
        self.check_q(q)?;
        self.check_q(v)?;
        self.check_q(tau)?;
        dynamics::forward_dynamics(&self.body, Base::Fixed, &Pose::identity(), q, v, tau, gravity)
            .map_err(|e| HandError::JointVector { expected: FINGER_DOF, got: e.to_string() })
    }

    /// 26×26 mass matrix with a free-floating palm: palm twist `(linear; angular)` in the palm
    /// frame first, then the joints (Pinocchio's free-flyer layout).
    pub fn mass_matrix_floating(&self, q: &[f64]) -> Result<DMatrix<f64>, HandError> {
        self.check_q(q)?;
        Ok(dynamics::mass_matrix(&self.body, Base::Free, q))
    }

    /// Bias forces with a free-floating palm at `palm_pose`; `v` has 26 entries (palm twist, then
    /// joint rates); gravity in the world frame.
    pub fn bias_forces_floating(&self, palm_pose: &Pose, q: &[f64], v: &[f64], gravity: &Vector3<f64>) -> Result<DVector<f64>, HandError> {
        self.check_q(q)?;
        if v.len() != 6 + FINGER_DOF || !v.iter().all(|x| x.is_finite()) {
            return Err(HandError::JointVector { expected: 6 + FINGER_DOF, got: format!("{} velocities", v.len()) });
        }
        Ok(dynamics::bias_forces(&self.body, Base::Free, palm_pose, q, v, gravity))
    }

    /// Completes a partial joint vector by the biomechanical couplings (see `couplings`).
    pub fn apply_couplings(&self, q_partial: &[f64], measured: &[bool]) -> Result<Vec<f64>, HandError> {
        if q_partial.len() != FINGER_DOF || measured.len() != FINGER_DOF {
            return Err(HandError::JointVector { expected: FINGER_DOF, got: format!("{} values and {} mask entries", q_partial.len(), measured.len()) });
        }
        Ok(apply_couplings(q_partial, measured, &self.joint_limits()))
    }
}
