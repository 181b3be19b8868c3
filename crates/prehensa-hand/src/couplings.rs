//! Biomechanical couplings between finger joints (thesis §I.4.2, Eq. I-2 … I-8) and joint-limit
//! clamping.
//!
//! Used when the input does not measure every joint: a 5-sensor glove, a lost marker, an
//! animation without a glove. Measured joints are never changed except to clamp them to their
//! limits; a glove that measures every joint needs none of this (§I.6.3).

use std::f64::consts::PI;

use prehensa_sim::ik::LinearCoupling;

use crate::anatomy::{dof_index, Finger, FINGER_DOF};

/// Clamps each joint to its `(lower, upper)` limit; NaN entries become the nearest limit to 0.
pub fn clamp_to_limits(q: &mut [f64], limits: &[(f64, f64)]) {
    for (v, &(lo, hi)) in q.iter_mut().zip(limits) {
        *v = if v.is_nan() { 0.0_f64.clamp(lo, hi) } else { v.clamp(lo, hi) };
    }
}

/// Equality couplings as `dependent = gain · source + offset`, for inverse kinematics:
/// long fingers PIP = 2·MCP (I-2) and DIP = 2/3·PIP = 4/3·MCP (I-3, Eq. III-55);
/// thumb MCP = 2(CMC − π/6) (I-7) and IP = 7/5·MCP (I-4).
pub fn equality_couplings() -> Vec<LinearCoupling> {
    let mut out = Vec::new();
    for finger in Finger::ALL {
        let d = |k| dof_index(finger, k);
        match finger {
            Finger::Thumb => {
                out.push(LinearCoupling { dof: d(2), source: d(1), gain: 2.0, offset: -PI / 3.0 });
                out.push(LinearCoupling { dof: d(3), source: d(1), gain: 2.0 * 7.0 / 5.0, offset: -7.0 / 5.0 * PI / 3.0 });
            }
            _ => {
                out.push(LinearCoupling { dof: d(2), source: d(1), gain: 2.0, offset: 0.0 });
                out.push(LinearCoupling { dof: d(3), source: d(1), gain: 4.0 / 3.0, offset: 0.0 });
            }
        }
    }
    out
}

/// Largest MCP abduction magnitude allowed at a given MCP flexion (I-5: the a/a range shrinks
/// linearly to zero as flexion reaches its maximum).
pub fn abduction_bound(flexion: f64, flexion_max: f64, abduction_limit: f64) -> f64 {
    if flexion_max <= 0.0 {
        return abduction_limit;
    }
    (1.0 - (flexion / flexion_max).clamp(0.0, 1.0)) * abduction_limit
}

/// Completes a partial joint vector: joints with `measured[j] == false` are filled from the
/// measured ones by the couplings, then the inequality couplings (I-5, I-6) are enforced on the
/// filled joints and every joint is clamped to its limit.
///
/// Filling rules, per finger, with `f` the base flexion (MCP; thumb CMC f/e):
/// - long finger: PIP = 2·MCP, DIP = 2/3·PIP, and inversely MCP = PIP/2 or 3/4·DIP;
/// - thumb: MCP = 2(CMC − π/6), IP = 7/5·MCP, and inversely CMC = MCP/2 + π/6 or from IP;
/// - an unmeasured long-finger MCP flexion with no measured joint on its finger takes the mean of
///   the neighbouring fingers' MCP flexions (none: 0), and the middle MCP then satisfies
///   I-6, `MCP_middle ≥ max(MCP_index − 25°, MCP_ring − 45°, MCP_middle_min)`;
/// - an unmeasured abduction is 0 (neutral), and any abduction that was filled is bounded by I-5.
///
/// I-8 (thumb MCP a/a = 7/5 CMC a/a) has no joint to act on: the model drops thumb MCP a/a,
/// as the thesis does.
pub fn apply_couplings(q_partial: &[f64], measured: &[bool], limits: &[(f64, f64)]) -> Vec<f64> {
    assert_eq!(q_partial.len(), FINGER_DOF);
    assert_eq!(measured.len(), FINGER_DOF);
    let mut q = q_partial.to_vec();
    let known = |j: usize| measured[j] && q_partial[j].is_finite();
    // Per finger: base flexion from whatever is measured on the finger.
    let mut base_flexion: [Option<f64>; 5] = [None; 5];
    for finger in Finger::ALL {
        let d = |k| dof_index(finger, k);
        let f = if known(d(1)) {
            Some(q_partial[d(1)])
        } else if known(d(2)) {
            Some(match finger {
                Finger::Thumb => q_partial[d(2)] / 2.0 + PI / 6.0,
                _ => q_partial[d(2)] / 2.0,
            })
        } else if known(d(3)) {
            Some(match finger {
                Finger::Thumb => q_partial[d(3)] * 5.0 / 7.0 / 2.0 + PI / 6.0,
                _ => q_partial[d(3)] * 3.0 / 4.0,
            })
        } else {
            None
        };
        base_flexion[finger.index()] = f;
    }
    // Long fingers with nothing measured follow their neighbours.
    for i in 1..5 {
        if base_flexion[i].is_none() {
            let neighbours: Vec<f64> = [i - 1, i + 1].into_iter().filter(|&n| (1..5).contains(&n)).filter_map(|n| base_flexion[n]).collect();
            let mean = if neighbours.is_empty() { 0.0 } else { neighbours.iter().sum::<f64>() / neighbours.len() as f64 };
            base_flexion[i] = Some(mean);
        }
    }
    for finger in Finger::ALL {
        let d = |k| dof_index(finger, k);
        let f = base_flexion[finger.index()].unwrap_or(limits[d(1)].0.max(0.0_f64.min(limits[d(1)].1)));
        if !known(d(1)) {
            q[d(1)] = f;
        }
        let (second, third) = match finger {
            Finger::Thumb => {
                let mcp = if known(d(2)) { q_partial[d(2)] } else { 2.0 * (q[d(1)] - PI / 6.0) };
                (mcp, 7.0 / 5.0 * mcp)
            }
            _ => {
                let pip = if known(d(2)) { q_partial[d(2)] } else { 2.0 * q[d(1)] };
                (pip, 2.0 / 3.0 * pip)
            }
        };
        if !known(d(2)) {
            q[d(2)] = second;
        }
        if !known(d(3)) {
            q[d(3)] = third;
        }
        if !known(d(0)) {
            q[d(0)] = 0.0;
        }
    }
    // I-6 on an unmeasured middle MCP.
    let (im, mm, rm) = (dof_index(Finger::Index, 1), dof_index(Finger::Middle, 1), dof_index(Finger::Ring, 1));
    if !known(mm) {
        let floor = (q[im] - 25f64.to_radians()).max(q[rm] - 45f64.to_radians()).max(limits[mm].0);
        q[mm] = q[mm].max(floor);
        if !known(dof_index(Finger::Middle, 2)) {
            q[dof_index(Finger::Middle, 2)] = 2.0 * q[mm];
        }
        if !known(dof_index(Finger::Middle, 3)) {
            q[dof_index(Finger::Middle, 3)] = 4.0 / 3.0 * q[mm];
        }
    }
    clamp_to_limits(&mut q, limits);
    // I-5 on filled long-finger abductions.
    for finger in &Finger::ALL[1..] {
        let (a, f) = (dof_index(*finger, 0), dof_index(*finger, 1));
        if !known(a) {
            let bound = abduction_bound(q[f], limits[f].1, limits[a].0.abs().max(limits[a].1.abs()));
            q[a] = q[a].clamp(-bound, bound).clamp(limits[a].0, limits[a].1);
        }
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anthropometry::TABLE_III_2_LIMITS_DEG;

    fn limits() -> Vec<(f64, f64)> {
        TABLE_III_2_LIMITS_DEG.iter().flatten().map(|(a, b)| (a.to_radians(), b.to_radians())).collect()
    }

    #[test]
    fn five_sensor_glove_completes_fingers() {
        // Only base flexions are measured (a 5-sensor glove).
        let mut q = vec![f64::NAN; 20];
        let mut measured = vec![false; 20];
        for (finger, v) in Finger::ALL.iter().zip([50.0_f64, 30.0, 30.0, 30.0, 30.0]) {
            q[dof_index(*finger, 1)] = v.to_radians();
            measured[dof_index(*finger, 1)] = true;
        }
        let out = apply_couplings(&q, &measured, &limits());
        let i = |f, k| out[dof_index(f, k)];
        assert!((i(Finger::Index, 2) - 60f64.to_radians()).abs() < 1e-12, "PIP = 2 MCP");
        assert!((i(Finger::Index, 3) - 40f64.to_radians()).abs() < 1e-12, "DIP = 2/3 PIP");
        assert!((i(Finger::Thumb, 2) - 2.0 * (50f64.to_radians() - PI / 6.0)).abs() < 1e-12, "I-7");
        assert!((i(Finger::Thumb, 3) - 1.4 * i(Finger::Thumb, 2)).abs() < 1e-12, "I-4");
        assert!(out.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn middle_follows_index_by_i6_and_limits_hold() {
        let mut q = vec![0.0; 20];
        let mut measured = vec![true; 20];
        q[dof_index(Finger::Index, 1)] = 90f64.to_radians();
        for k in 0..4 {
            measured[dof_index(Finger::Middle, k)] = false;
        }
        let out = apply_couplings(&q, &measured, &limits());
        assert!(out[dof_index(Finger::Middle, 1)] >= 65f64.to_radians() - 1e-12);
        // PIP = 2·MCP would be 130°, above the 110° limit: clamped.
        assert!((out[dof_index(Finger::Middle, 2)] - 110f64.to_radians()).abs() < 1e-12);
        // Measured joints are untouched.
        assert_eq!(out[dof_index(Finger::Index, 1)], 90f64.to_radians());
    }

    #[test]
    fn abduction_range_shrinks_with_flexion() {
        assert_eq!(abduction_bound(0.0, 1.0, 0.5), 0.5);
        assert!((abduction_bound(0.5, 1.0, 0.5) - 0.25).abs() < 1e-15);
        assert_eq!(abduction_bound(1.0, 1.0, 0.5), 0.0);
    }
}
