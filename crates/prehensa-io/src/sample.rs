//! The one input model every source produces and the hand controllers consume: a time-stamped
//! `HandSample` per hand, carrying whichever of the palm pose, the 20 joint angles, raw glove
//! channels, fingertip positions or XR joint poses the source measured (absent means not
//! measured, or not valid this sample).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use prehensa_hand::Side;
use prehensa_sim::se3::Pose;

/// The number of finger joints in our hand model (the order of `prehensa_hand::anatomy::joint_names`).
pub const JOINTS: usize = 20;

/// A palm pose: position (m) and orientation quaternion x, y, z, w, in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PalmPose {
    pub position: [f64; 3],
    pub quaternion: [f64; 4],
}

impl PalmPose {
    /// The pose as a rigid transform (the quaternion normalised), or None when it is not finite
    /// or has no length.
    pub fn to_pose(&self) -> Option<Pose> {
        if !self.position.iter().chain(&self.quaternion).all(|x| x.is_finite()) {
            return None;
        }
        let [x, y, z, w] = self.quaternion;
        let q = Quaternion::new(w, x, y, z);
        if q.norm() < 1e-9 {
            return None;
        }
        let rotation: Matrix3<f64> = UnitQuaternion::from_quaternion(q).to_rotation_matrix().into_inner();
        Some(Pose::new(rotation, Vector3::from(self.position)))
    }

    /// A pose's position and quaternion.
    pub fn from_pose(pose: &Pose) -> Self {
        // The direct conversion (the iterative `from_matrix` can miss a half turn entirely).
        let q = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(pose.rotation));
        Self { position: pose.translation.into(), quaternion: [q.i, q.j, q.k, q.w] }
    }
}

/// One measurement of one hand.
#[derive(Clone, Debug, PartialEq)]
pub struct HandSample {
    /// The source's time stamp, s.
    pub time: f64,
    pub side: Side,
    pub palm: Option<PalmPose>,
    /// Joint angles, rad, in our joint order.
    pub joints: Option<[f64; JOINTS]>,
    /// A glove's raw sensor values (its own units; calibration turns them into angles).
    pub glove: Option<Vec<f64>>,
    /// Fingertip positions in the world, m (thumb … little).
    pub fingertips: Option<[[f64; 3]; 5]>,
    /// XR hand-joint poses (26 OpenXR or 25 WebXR), each position and quaternion x y z w.
    pub xr_joints: Option<Vec<[f64; 7]>>,
}

impl HandSample {
    /// A sample with nothing measured.
    pub fn empty(time: f64, side: Side) -> Self {
        Self { time, side, palm: None, joints: None, glove: None, fingertips: None, xr_joints: None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn half_turns_survive_the_quaternion() {
        // Every palm-up hand is a half turn about a horizontal axis; the iterative matrix-to-
        // quaternion extraction returned the identity for some of them.
        for yaw in [0.0, 0.3, 1.2, std::f64::consts::FRAC_PI_2, 2.5] {
            let palm_up = Matrix3::new(0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
            let rotation = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw).into_inner() * palm_up;
            let pose = Pose::new(rotation, Vector3::new(0.1, 0.2, 0.3));
            let back = PalmPose::from_pose(&pose).to_pose().unwrap();
            assert!((back.rotation - rotation).norm() < 1e-12, "yaw {yaw}: {}", back.rotation);
            assert!((back.translation - pose.translation).norm() < 1e-15);
        }
    }
}
