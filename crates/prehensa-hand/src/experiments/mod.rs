//! Grasp experiments on the hand's pads with closed-form expectations (thesis §IV.4.5).

pub mod pinch;
pub mod power_grasp;
pub mod finger_flexion;
