//! The hand specification: every number that defines a hand, in SI units.
//!
//! A `HandSpec` is what a model file holds (see `model_file`) and what anthropometry produces
//! (see `anthropometry`); `build` turns it into a multibody.

use nalgebra::Vector3;

use crate::anatomy::{Finger, Side};

/// One phalanx (or the thumb metacarpal), modelled as a capsule along its axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentSpec {
    /// Joint centre to joint centre (or to the fingertip), metres.
    pub length: f64,
    /// Radius of the rigid bone capsule (collision core under the pads), metres.
    pub bone_radius: f64,
    /// Radius of the whole segment (bone and soft tissue) used for its mass and inertia, metres.
    pub flesh_radius: f64,
}

/// A finger's placement on the palm, its segments and joint limits.
#[derive(Clone, Debug, PartialEq)]
pub struct FingerSpec {
    /// Which finger.
    pub finger: Finger,
    /// Centre of the base joint (MCP, thumb CMC) in the palm frame, metres.
    pub base_position: Vector3<f64>,
    /// Orientation of the finger's rest frame in the palm frame, URDF roll-pitch-yaw, radians.
    pub base_rpy: Vector3<f64>,
    /// Segments, proximal to distal ([`Finger::segment_names`]).
    pub segments: [SegmentSpec; 3],
    /// `(lower, upper)` joint limits in kinematic order ([`Finger::joint_keys`]), radians.
    pub limits: [(f64, f64); 4],
}

/// The palm: one rigid box centred at the palm frame origin (thesis §III.2–3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PalmSpec {
    /// Extent along x, wrist to the MCP line, metres.
    pub length: f64,
    /// Extent along y (radio-ulnar), metres.
    pub width: f64,
    /// Extent along z (palmar-dorsal), metres.
    pub thickness: f64,
}

/// The pads' tissue.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PadMaterial {
    /// Human finger pad: E = 0.07 MPa, ν = 0.49, locking-free element (see `docs/pads.md`).
    Human,
    /// The thesis's rubber: E = 10 MPa, ν = 0.49, plain P1 element.
    Rubber,
}

impl PadMaterial {
    /// Parses `human` or `rubber`.
    pub fn parse(s: &str) -> Option<PadMaterial> {
        match s {
            "human" => Some(PadMaterial::Human),
            "rubber" => Some(PadMaterial::Rubber),
            _ => None,
        }
    }

    /// The name `parse` reads.
    pub fn as_str(self) -> &'static str {
        match self {
            PadMaterial::Human => "human",
            PadMaterial::Rubber => "rubber",
        }
    }
}

/// An ellipsoidal palm pad, in the palm frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PalmPadSpec {
    /// Centre, metres.
    pub centre: Vector3<f64>,
    /// Semi-axes along the palm axes, metres.
    pub semi_axes: Vector3<f64>,
}

/// A finger segment's pad, in the segment's link frame (x along the bone from its joint, z
/// dorsal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FingerPadSpec {
    /// A fingertip pulp: an ellipsoid.
    Pulp {
        /// Centre, metres.
        centre: Vector3<f64>,
        /// Semi-axes along the link axes, metres.
        semi_axes: Vector3<f64>,
    },
    /// A phalangeal pad: a shell around the bone axis, centred on the palmar side (−z).
    Shell {
        /// Where it starts along the bone, metres.
        start: f64,
        /// Its length along the bone, metres.
        length: f64,
        /// Inner radius (on the bone), metres.
        inner_radius: f64,
        /// Outer radius (the skin), metres.
        outer_radius: f64,
        /// Angle it wraps around the bone, radians (π: the palmar half).
        arc: f64,
    },
}

impl FingerPadSpec {
    /// The thesis's placement from a segment's size: a pulp under the distal half of a distal
    /// phalanx (semi-axes 0.55 L, 0.95 r, 0.85 r, shifted palmar by 0.3 (r − r_bone)); else a
    /// palmar half shell from bone to skin over the middle 80 %.
    pub fn derived(segment: &SegmentSpec, distal: bool) -> FingerPadSpec {
        let (l, rb, rf) = (segment.length, segment.bone_radius, segment.flesh_radius);
        if distal {
            FingerPadSpec::Pulp { centre: Vector3::new(0.55 * l, 0.0, -0.3 * (rf - rb)), semi_axes: Vector3::new(0.55 * l, 0.95 * rf, 0.85 * rf) }
        } else {
            FingerPadSpec::Shell { start: 0.1 * l, length: 0.8 * l, inner_radius: rb, outer_radius: rf, arc: std::f64::consts::PI }
        }
    }
}

/// The soft pads: fingertip pulps, phalangeal pads, palm pads (thesis §I.5, §IV.4).
#[derive(Clone, Debug, PartialEq)]
pub struct PadsSpec {
    /// Tissue.
    pub material: PadMaterial,
    /// Young's modulus replacing the material's own (a calibrated tissue), Pa.
    pub young: Option<f64>,
    /// Cells across a fingertip pulp or palm pad (ellipsoids).
    pub resolution: usize,
    /// Cells through the thickness of a phalangeal pad (shell).
    pub shell_resolution: usize,
    /// Pad nodes within this distance of the bone (or palm box) surface are fixed to it, metres.
    pub attach_distance: f64,
    /// Thenar, hypothenar and metacarpo-phalangeal pads.
    pub palm: [PalmPadSpec; 3],
    /// Each finger's pads, segment by segment ([`Finger::ALL`] order; `None`: no pad there, as
    /// on the thumb metacarpal, which lies under the thenar pad).
    pub fingers: [[Option<FingerPadSpec>; 3]; 5],
}

impl PadsSpec {
    /// The thesis's finger pads for these fingers ([`FingerPadSpec::derived`]; none on the thumb
    /// metacarpal).
    pub fn derived_finger_pads(fingers: &[FingerSpec; 5]) -> [[Option<FingerPadSpec>; 3]; 5] {
        std::array::from_fn(|f| {
            std::array::from_fn(|s| (!(fingers[f].finger == Finger::Thumb && s == 0)).then(|| FingerPadSpec::derived(&fingers[f].segments[s], s == 2)))
        })
    }
}

/// Everything that defines one hand.
#[derive(Clone, Debug, PartialEq)]
pub struct HandSpec {
    /// Model name.
    pub name: String,
    /// The side the numbers describe; the other side is built as the mirror image.
    pub side: Side,
    /// Density of the segments' tissue, kg/m³.
    pub tissue_density: f64,
    /// The palm box.
    pub palm: PalmSpec,
    /// The five fingers in [`Finger::ALL`] order.
    pub fingers: [FingerSpec; 5],
    /// The soft pads.
    pub pads: PadsSpec,
}

impl HandSpec {
    /// The finger's specification.
    pub fn finger(&self, finger: Finger) -> &FingerSpec {
        &self.fingers[finger.index()]
    }

    /// The 20 joint limits in joint-vector order, radians.
    pub fn joint_limits(&self) -> Vec<(f64, f64)> {
        self.fingers.iter().flat_map(|f| f.limits).collect()
    }

    /// Hand length as anthropometry defines it: wrist line (the palm's proximal face, on the
    /// middle finger's axis) to the tip of the extended middle finger, metres.
    pub fn hand_length(&self) -> f64 {
        let middle = self.finger(Finger::Middle);
        let finger: f64 = middle.segments.iter().map(|s| s.length).sum();
        let along_x = prehensa_sim::se3::rotation_from_rpy(middle.base_rpy)[(0, 0)];
        middle.base_position[0] + along_x * finger + 0.5 * self.palm.length
    }
}
