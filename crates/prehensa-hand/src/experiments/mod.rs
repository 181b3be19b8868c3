//! Grasp experiments on the hand's pads with closed-form expectations (thesis §IV.4.5).

pub mod finger_flexion;
pub mod pinch;
pub mod power_grasp;
