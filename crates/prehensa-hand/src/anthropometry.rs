//! Building a consistent hand from a hand length, or from sex and percentile (SPEC §1).
//!
//! Every length is a published ratio times the hand length (styloid/wrist crease to the tip of
//! the middle finger); sources are in `docs/anthropometry.md`:
//! - segment lengths: Buchholz, Armstrong & Goldstein (1992), Ergonomics 35(3):261–273, the
//!   coefficients the thesis's Table III.3 also follows (index 0.245, middle 0.266 for the
//!   proximal phalanges — annex A.1 §4);
//! - palm width 0.44 (annex A.1 §4), palm thickness 0.15 (Table TA1.10, D. Chaffin column:
//!   29 mm for a 193 mm median male hand);
//! - hand-length percentiles: Table TA1.10, FAA column (FAA Human Factors Design Standard, 2003).

use nalgebra::Vector3;
use thiserror::Error;

use crate::anatomy::{Finger, Side};
use crate::spec::{FingerSpec, HandSpec, PadMaterial, PadsSpec, PalmPadSpec, PalmSpec, SegmentSpec};

/// Segment length / hand length, proximal to distal, Buchholz et al. (1992) Table 2.
/// The thumb's three are metacarpal, proximal and distal phalanx.
pub const SEGMENT_RATIOS: [[f64; 3]; 5] = [[0.251, 0.196, 0.158], [0.245, 0.143, 0.097], [0.266, 0.170, 0.108], [0.244, 0.165, 0.107], [0.204, 0.117, 0.093]];

/// Metacarpal length / hand length of the four long fingers (index…little), Buchholz et al. (1992);
/// used only to stagger the MCP joints along the palm.
pub const METACARPAL_RATIOS: [f64; 4] = [0.374, 0.373, 0.336, 0.295];

/// Palm width / hand length (thesis annex A.1 §4: 0.44 ± 0.007).
pub const PALM_WIDTH_RATIO: f64 = 0.44;

/// Palm thickness / hand length (Table TA1.10: 29 mm thickness for the 193 mm median male hand).
pub const PALM_THICKNESS_RATIO: f64 = 0.15;

/// Segment (bone + tissue) radius / hand length, proximal to distal: half the finger breadths
/// (modelling choice, see `docs/anthropometry.md`); ring and little are scaled by 0.95 and 0.85.
const FLESH_RADIUS_RATIOS: [[f64; 3]; 5] = [
    [0.060, 0.058, 0.055],
    [0.052, 0.047, 0.042],
    [0.052, 0.047, 0.042],
    [0.052 * 0.95, 0.047 * 0.95, 0.042 * 0.95],
    [0.052 * 0.85, 0.047 * 0.85, 0.042 * 0.85],
];

/// Bone capsule radius as a fraction of the segment radius (phalangeal shaft ≈ 45 % of the
/// finger's half-breadth; modelling choice).
const BONE_TO_FLESH: f64 = 0.45;

/// Radio-ulnar position of the base joints as a fraction of palm width (y towards the thumb),
/// thumb first.
const BASE_Y_FRACTION: [f64; 5] = [0.40, 0.32, 0.08, -0.15, -0.36];

/// Rest orientation of each finger, URDF roll-pitch-yaw in degrees (fingers fan out slightly;
/// the thumb metacarpal points distally and radially, tilted palmar, pronated so that its
/// flexions curl towards the palm).
const BASE_RPY_DEG: [[f64; 3]; 5] = [[-70.0, 20.0, 40.0], [0.0, 0.0, 4.0], [0.0, 0.0, 0.0], [0.0, 0.0, -4.0], [0.0, 0.0, -9.0]];

/// Thumb CMC: distance from the wrist line along x, and depth below the MCP plane, as fractions
/// of hand length and palm thickness.
const THUMB_CMC_X_RATIO: f64 = 0.10;
const THUMB_CMC_Z_FRACTION: f64 = -0.30;

/// Joint limits of Table III.2 in degrees (the lower value where the thesis gives a range),
/// in kinematic order of [`Finger::joint_keys`].
pub const TABLE_III_2_LIMITS_DEG: [[(f64, f64); 4]; 5] = [
    [(0.0, 35.0), (-25.0, 120.0), (10.0, 90.0), (0.0, 65.0)],
    [(-30.0, 30.0), (0.0, 90.0), (0.0, 110.0), (0.0, 65.0)],
    [(0.0, 0.0), (0.0, 90.0), (0.0, 110.0), (0.0, 65.0)],
    [(-15.0, 15.0), (0.0, 90.0), (0.0, 110.0), (0.0, 65.0)],
    [(-15.0, 15.0), (0.0, 90.0), (0.0, 110.0), (0.0, 65.0)],
];

/// Palm pads (thenar, hypothenar, metacarpo-phalangeal), centred on the palmar face: centre and
/// semi-axes as fractions of palm length, width and thickness (modelling choice after the pad
/// anatomy of thesis Fig. I.19; see `docs/pads.md`).
const PALM_PAD_FRACTIONS: [([f64; 3], [f64; 3]); 3] =
    [([-0.20, 0.25, -0.5], [0.25, 0.15, 0.35]), ([-0.10, -0.30, -0.5], [0.30, 0.12, 0.30]), ([0.36, 0.02, -0.5], [0.10, 0.42, 0.30])];

/// Default pads: human tissue, 4 cells across an ellipsoid, 1 through a shell, 0.5 mm attachment —
/// the real-time meshing (4 320 tetrahedra for the whole hand; the pulp's force at 2.5 mm is
/// within 2 % of the finer meshes', see `docs/pads.md`); finer meshes by raising both.
pub fn default_pads(palm: &PalmSpec, fingers: &[FingerSpec; 5]) -> PadsSpec {
    let dims = Vector3::new(palm.length, palm.width, palm.thickness);
    PadsSpec {
        fingers: PadsSpec::derived_finger_pads(fingers),
        material: PadMaterial::Human,
        young: None,
        resolution: 4,
        shell_resolution: 1,
        attach_distance: 5e-4,
        palm: PALM_PAD_FRACTIONS.map(|(c, a)| PalmPadSpec { centre: Vector3::from(c).component_mul(&dims), semi_axes: Vector3::from(a).component_mul(&dims) }),
    }
}

/// Tissue density of the hand segments, kg/m³ (Dempster 1955 / Chandler et al. 1975 report
/// ≈ 1.1 g/cm³ for the hand).
pub const TISSUE_DENSITY: f64 = 1100.0;

/// Biological sex of the population a percentile refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sex {
    /// Men.
    Male,
    /// Women.
    Female,
}

impl Sex {
    /// Parses `"male"` or `"female"`.
    pub fn parse(s: &str) -> Option<Sex> {
        match s {
            "male" | "m" | "men" => Some(Sex::Male),
            "female" | "f" | "women" => Some(Sex::Female),
            _ => None,
        }
    }
}

/// Percentiles tabulated in Table TA1.10 (FAA column).
pub const TABLE_PERCENTILES: [f64; 5] = [1.0, 5.0, 50.0, 95.0, 99.0];
/// Hand lengths of Table TA1.10 (FAA), men, millimetres.
pub const MALE_HAND_LENGTH_MM: [f64; 5] = [173.0, 179.0, 193.0, 211.0, 219.0];
/// Hand lengths of Table TA1.10 (FAA), women, millimetres.
pub const FEMALE_HAND_LENGTH_MM: [f64; 5] = [159.0, 165.0, 180.0, 197.0, 205.0];

/// A request anthropometry cannot serve.
#[derive(Debug, Error, PartialEq)]
pub enum AnthropometryError {
    /// Hand length outside what a human (child to large adult) has.
    #[error("hand length {0} m is outside the supported 0.10–0.30 m")]
    HandLength(f64),
    /// Percentile outside the table's range.
    #[error("percentile {0} is outside the tabulated 1–99")]
    Percentile(f64),
}

/// Standard normal quantile (Acklam's rational approximation, relative error < 1.2e-9).
// The coefficients as Acklam published them, digit for digit.
#[allow(clippy::excessive_precision)]
fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [-3.969683028665376e1, 2.209460984245205e2, -2.759285104469687e2, 1.383577518672690e2, -3.066479806614716e1, 2.506628277459239];
    const B: [f64; 5] = [-5.447609879822406e1, 1.615858368580409e2, -1.556989798598866e2, 6.680131188771972e1, -1.328068155288572e1];
    const C: [f64; 6] = [-7.784894002430293e-3, -3.223964580411365e-1, -2.400758277161838, -2.549732539343734, 4.374664141464968, 2.938163982698783];
    const D: [f64; 4] = [7.784695709041462e-3, 3.224671290700398e-1, 2.445134137142996, 3.754408661907416];
    let tail = |q: f64| (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5]) / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0);
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Hand length (metres) of a percentile: the table's values at its percentiles, interpolated
/// linearly in normal score between them (so a skewed distribution is followed piecewise).
pub fn hand_length_for_percentile(sex: Sex, percentile: f64) -> Result<f64, AnthropometryError> {
    if !(1.0..=99.0).contains(&percentile) {
        return Err(AnthropometryError::Percentile(percentile));
    }
    let table = match sex {
        Sex::Male => MALE_HAND_LENGTH_MM,
        Sex::Female => FEMALE_HAND_LENGTH_MM,
    };
    if let Some(k) = TABLE_PERCENTILES.iter().position(|&p| p == percentile) {
        return Ok(table[k] * 1e-3);
    }
    let z = normal_quantile(percentile / 100.0);
    let zs: Vec<f64> = TABLE_PERCENTILES.iter().map(|p| normal_quantile(p / 100.0)).collect();
    let k = (0..4).find(|&k| z <= zs[k + 1]).unwrap_or(3);
    let t = (z - zs[k]) / (zs[k + 1] - zs[k]);
    Ok((table[k] + t * (table[k + 1] - table[k])) * 1e-3)
}

/// A hand of the given length (metres) built from the published ratios, described as a right
/// hand (a left one is its mirror image).
pub fn hand_from_length(hand_length: f64) -> Result<HandSpec, AnthropometryError> {
    if !(0.10..=0.30).contains(&hand_length) {
        return Err(AnthropometryError::HandLength(hand_length));
    }
    let hl = hand_length;
    let middle_finger: f64 = SEGMENT_RATIOS[2].iter().sum::<f64>() * hl;
    // The palm runs from the wrist line to the MCP line, so wrist-to-middle-tip is the hand length.
    let palm = PalmSpec { length: hl - middle_finger, width: PALM_WIDTH_RATIO * hl, thickness: PALM_THICKNESS_RATIO * hl };
    let fingers: Vec<FingerSpec> = Finger::ALL
        .iter()
        .map(|&finger| {
            let f = finger.index();
            let x = match finger {
                Finger::Thumb => -0.5 * palm.length + THUMB_CMC_X_RATIO * hl,
                _ => 0.5 * palm.length - (METACARPAL_RATIOS[1] - METACARPAL_RATIOS[f - 1]) * hl,
            };
            let z = if finger == Finger::Thumb { THUMB_CMC_Z_FRACTION * palm.thickness } else { 0.0 };
            let segments = std::array::from_fn(|s| {
                let flesh = FLESH_RADIUS_RATIOS[f][s] * hl;
                SegmentSpec { length: SEGMENT_RATIOS[f][s] * hl, bone_radius: BONE_TO_FLESH * flesh, flesh_radius: flesh }
            });
            FingerSpec {
                finger,
                base_position: Vector3::new(x, BASE_Y_FRACTION[f] * palm.width, z),
                base_rpy: Vector3::from(BASE_RPY_DEG[f]).map(f64::to_radians),
                segments,
                limits: TABLE_III_2_LIMITS_DEG[f].map(|(lo, hi)| (lo.to_radians(), hi.to_radians())),
            }
        })
        .collect();
    let fingers: [FingerSpec; 5] = fingers.try_into().expect("five fingers");
    Ok(HandSpec {
        name: format!("anthropometric-{:.1}mm", hl * 1e3),
        side: Side::Right,
        tissue_density: TISSUE_DENSITY,
        palm,
        pads: default_pads(&palm, &fingers),
        fingers,
    })
}

/// A hand for a sex and percentile of Table TA1.10 (FAA column).
pub fn hand_from_percentile(sex: Sex, percentile: f64) -> Result<HandSpec, AnthropometryError> {
    let mut spec = hand_from_length(hand_length_for_percentile(sex, percentile)?)?;
    let who = match sex {
        Sex::Male => "male",
        Sex::Female => "female",
    };
    spec.name = format!("{who}-p{percentile}");
    Ok(spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_percentiles_are_exact_and_interpolation_is_monotone() {
        assert_eq!(hand_length_for_percentile(Sex::Male, 5.0).unwrap(), 0.179);
        assert_eq!(hand_length_for_percentile(Sex::Female, 95.0).unwrap(), 0.197);
        let mut last = 0.0;
        for p in 1..=99 {
            let l = hand_length_for_percentile(Sex::Female, p as f64).unwrap();
            assert!(l > last);
            last = l;
        }
        assert!(hand_length_for_percentile(Sex::Male, 0.5).is_err());
        assert!((normal_quantile(0.95) - 1.6448536269514722).abs() < 1e-8);
    }

    #[test]
    fn every_length_is_its_ratio_of_hand_length() {
        for sex in [Sex::Male, Sex::Female] {
            for p in [5.0, 50.0, 95.0] {
                let spec = hand_from_percentile(sex, p).unwrap();
                let hl = hand_length_for_percentile(sex, p).unwrap();
                assert!((spec.hand_length() - hl).abs() < 1e-12, "wrist-to-middle-tip equals hand length");
                assert!((spec.palm.width / hl - 0.44).abs() < 1e-12);
                for finger in Finger::ALL {
                    for (segment, expected) in spec.finger(finger).segments.iter().zip(SEGMENT_RATIOS[finger.index()]) {
                        assert!((segment.length / hl - expected).abs() < 1e-12);
                    }
                }
            }
        }
    }

    #[test]
    fn buchholz_ratios_agree_with_the_thesis_table() {
        // Table III.3 (thesis, long fingers, mm) divided by its implied hand length must give the
        // Buchholz coefficients to their three printed digits: two independent sources agree.
        let table = [[54.0, 31.5, 21.4], [58.7, 37.5, 23.8], [53.8, 36.4, 23.6], [45.0, 25.8, 20.5]];
        let hand_length = 120.0 / SEGMENT_RATIOS[2].iter().sum::<f64>();
        for (f, row) in table.iter().enumerate() {
            for s in 0..3 {
                let ratio = row[s] / hand_length;
                assert!((ratio - SEGMENT_RATIOS[f + 1][s]).abs() < 0.0012, "finger {f} segment {s}: {ratio}");
            }
        }
    }
}
