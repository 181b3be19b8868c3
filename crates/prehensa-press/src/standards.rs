//! The safety distances of the standards a press-brake workstation is checked against (SI
//! units in and out; docs/safety-standards.md gives the sources and every rule):
//!
//! - ISO 13855:2010, positioning of safeguards with respect to the approach speeds of parts of
//!   the human body: the minimum distance `S = K T + C` from a protective device's detection
//!   zone to the hazard, for a light curtain of detection capability `d` approached normally
//!   (§6.2: `K` 2000 mm/s, recomputed with 1600 mm/s above 500 mm, `C = 8 (d − 14)`, at least
//!   100 mm; `C = 850 mm` above 40 mm), multi-beam and single-beam devices (§6.2.4–6.2.5:
//!   1600 mm/s, `C` 850 and 1200 mm), a horizontal field approached in parallel (§6.3:
//!   `C = 1200 − 0.4 H`, at least 850 mm, `H ≤ 1000 mm`, `d ≤ H/15 + 50`), two-hand control (§8:
//!   `C = 250 mm`). `T` is the device's response plus the machine's stopping time.
//! - The press brake's laser AOPD, which ISO 13855 does not cover: its beams below the punch tip
//!   must be further below it than the ram travels from the interruption to standstill at its
//!   closing speed (the Lazer Safe manual's rule that the laser-to-punch distance is set by the
//!   machine's stopping distance; EN 12622 requires the stop before the tools close on a
//!   finger).
//! - ISO 13857:2008 Table 4, reaching through regular openings, persons 14 years and older.

/// A protective device of ISO 13855's kinds (and the laser AOPD).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Device {
    /// A light curtain (ESPE) of detection capability `resolution`, m.
    LightCurtain {
        resolution: f64,
    },
    /// Separate beams: 2, 3 or 4.
    MultiBeam {
        beams: usize,
    },
    SingleBeam,
    TwoHand,
    /// A laser AOPD on the ram, the ram closing at `closing_speed`, m/s.
    LaserAopd {
        closing_speed: f64,
    },
}

/// How the body approaches the detection zone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Approach {
    /// Across a vertical detection zone (the usual light curtain in front of a machine).
    Normal,
    /// Along a horizontal detection zone at `height` above the reference plane.
    Parallel,
}

/// A minimum distance and how it was found.
#[derive(Clone, Debug, PartialEq)]
pub struct MinimumDistance {
    /// S, m.
    pub distance: f64,
    /// The approach speed used, m/s (for the laser AOPD: the ram's closing speed).
    pub k: f64,
    /// The additional distance C, m.
    pub c: f64,
    /// T, s.
    pub time: f64,
    /// The clause or rule applied.
    pub rule: &'static str,
    /// Each step, in words with its numbers.
    pub steps: Vec<String>,
}

/// Why a distance cannot be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StandardError {
    #[error("{field}: expected {expected}, got {value}")]
    Input { field: &'static str, expected: String, value: f64 },
}

fn check(ok: bool, field: &'static str, expected: &str, value: f64) -> Result<(), StandardError> {
    if ok {
        Ok(())
    } else {
        Err(StandardError::Input { field, expected: expected.into(), value })
    }
}

const MM: f64 = 1e-3;

/// ISO 13855's minimum distance of `device` with total time `time` (s: the device's response
/// plus the machine's stopping time), approached `approach`; `height` (m) is the height of a
/// parallel approach's detection zone.
pub fn iso13855(device: Device, time: f64, approach: Approach, height: Option<f64>) -> Result<MinimumDistance, StandardError> {
    check(time.is_finite() && time >= 0.0, "response_s", "a time ≥ 0 s (device response plus machine stopping time)", time)?;
    let mut steps = Vec::new();
    let mm = |x: f64| x / MM;
    let result = |distance: f64, k: f64, c: f64, rule: &'static str, steps: Vec<String>| MinimumDistance { distance, k, c, time, rule, steps };
    if approach == Approach::Parallel {
        let Device::LightCurtain { resolution } = device else {
            return Err(StandardError::Input { field: "approach", expected: "a light curtain for a parallel approach".into(), value: f64::NAN });
        };
        let h = height.ok_or(StandardError::Input {
            field: "height_mm",
            expected: "the detection zone's height for a parallel approach".into(),
            value: f64::NAN,
        })?;
        check(h.is_finite() && (0.0..=1.0).contains(&h), "height_mm", "a height of 0–1000 mm (ISO 13855 §6.3: at most 1000 mm)", mm(h))?;
        check(resolution.is_finite() && resolution > 0.0, "resolution_mm", "a detection capability > 0", mm(resolution))?;
        // The zone may not be so high that the device's capability misses a leg: H ≥ 15 (d − 50).
        let largest = (h / MM / 15.0 + 50.0) * MM;
        check(
            resolution <= largest + 1e-12,
            "resolution_mm",
            &format!("at most H/15 + 50 = {:.1} mm at this height (ISO 13855 §6.3)", mm(largest)),
            mm(resolution),
        )?;
        let k = 1.6;
        let mut c = 1.2 - 0.4 * h;
        steps.push(format!("parallel approach: S = 1600 mm/s × T + (1200 − 0.4 H) = 1600 × {time:.4} + (1200 − 0.4 × {:.0})", mm(h)));
        if c < 0.85 {
            steps.push(format!("C = {:.0} mm < 850 mm: C = 850 mm", mm(c)));
            c = 0.85;
        }
        if h < 0.3 {
            steps.push("H < 300 mm: a person could crawl under the zone; the standard asks for it to be taken into account".into());
        }
        let s = k * time + c;
        steps.push(format!("S = {:.0} mm", mm(s)));
        return Ok(result(s, k, c, "ISO 13855:2010 §6.3 (parallel approach)", steps));
    }
    // The devices whose distance is `1600 mm/s × T + C` with a fixed C.
    let fixed = |c: f64, what: String, rule: &'static str| {
        let s = 1.6 * time + c;
        let steps = vec![format!("{what}: S = 1600 mm/s × T + {:.0} mm = 1600 × {time:.4} + {:.0}", mm(c), mm(c)), format!("S = {:.0} mm", mm(s))];
        Ok(result(s, 1.6, c, rule, steps))
    };
    match device {
        Device::LightCurtain { resolution } => {
            check(resolution.is_finite() && resolution > 0.0, "resolution_mm", "a detection capability > 0", mm(resolution))?;
            if resolution > 0.04 {
                check(resolution <= 0.07, "resolution_mm", "at most 70 mm for a curtain (above: separate beams)", mm(resolution))?;
                return fixed(0.85, format!("d = {:.0} mm > 40 mm", mm(resolution)), "ISO 13855:2010 §6.2 (detection capability over 40 mm)");
            }
            let c = (8.0 * (mm(resolution) - 14.0)).max(0.0) * MM;
            steps.push(format!("d = {:.1} mm ≤ 40 mm: C = 8 (d − 14) = {:.0} mm (not below 0)", mm(resolution), mm(c)));
            let s2000 = 2.0 * time + c;
            steps.push(format!("S = 2000 mm/s × T + C = 2000 × {time:.4} + {:.0} = {:.1} mm", mm(c), mm(s2000)));
            if s2000 <= 0.5 {
                if s2000 < 0.1 {
                    steps.push("S < 100 mm: S = 100 mm (the least distance)".into());
                    return Ok(result(0.1, 2.0, c, "ISO 13855:2010 §6.2 (d ≤ 40 mm, K = 2000 mm/s, at least 100 mm)", steps));
                }
                return Ok(result(s2000, 2.0, c, "ISO 13855:2010 §6.2 (d ≤ 40 mm, K = 2000 mm/s)", steps));
            }
            let s1600 = 1.6 * time + c;
            steps.push(format!("S > 500 mm: recomputed with 1600 mm/s: 1600 × {time:.4} + {:.0} = {:.1} mm", mm(c), mm(s1600)));
            if s1600 < 0.5 {
                steps.push("recomputed S < 500 mm: S = 500 mm".into());
                return Ok(result(0.5, 1.6, c, "ISO 13855:2010 §6.2 (d ≤ 40 mm, recomputed, at least 500 mm)", steps));
            }
            Ok(result(s1600, 1.6, c, "ISO 13855:2010 §6.2 (d ≤ 40 mm, recomputed with K = 1600 mm/s)", steps))
        }
        Device::MultiBeam { beams } => {
            check((2..=4).contains(&beams), "beams", "2, 3 or 4 separate beams (heights 400/900, 300/700/1100, 300/600/900/1200 mm)", beams as f64)?;
            let heights = match beams {
                2 => "400, 900",
                3 => "300, 700, 1100",
                _ => "300, 600, 900, 1200",
            };
            fixed(0.85, format!("{beams} beams at {heights} mm"), "ISO 13855:2010 §6.2 (multiple separate beams)")
        }
        Device::SingleBeam => fixed(1.2, "single beam at 750 mm".into(), "ISO 13855:2010 §6.2 (single beam)"),
        // C may be 0 where shrouding keeps hands and arms from encroaching; 250 mm is given.
        Device::TwoHand => fixed(0.25, "two-hand control".into(), "ISO 13855:2010 §8 (two-hand control devices)"),
        Device::LaserAopd { closing_speed } => {
            check(closing_speed.is_finite() && closing_speed > 0.0, "speed_mm_s", "the ram's closing speed > 0", closing_speed / MM)?;
            let s = closing_speed * time;
            steps.push(format!(
                "laser AOPD: the ram closing at {:.0} mm/s travels v × T = {:.0} × {time:.4} = {:.1} mm from the interruption to standstill (at most: it decelerates)",
                closing_speed / MM,
                closing_speed / MM,
                mm(s)
            ));
            steps.push("the protection zone (its lowest beam) must lie further below the punch tip than that".into());
            Ok(result(s, closing_speed, 0.0, "laser AOPD below the punch tip: the machine's stopping distance (not in ISO 13855)", steps))
        }
    }
}

/// The opening of ISO 13857's Table 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Opening {
    Slot,
    Square,
    Round,
}

/// ISO 13857:2008 Table 4 (persons 14 years and older): for an opening of size `e` (a slot's
/// width, a square's side, a round hole's diameter; mm, exclusive lower bound) the part of
/// the body that reaches through and the safety distance (mm) for a slot, square and round.
pub const TABLE_4: [(f64, f64, &str, [f64; 3]); 9] = [
    (0.0, 4.0, "fingertip", [2.0, 2.0, 2.0]),
    (4.0, 6.0, "fingertip", [10.0, 5.0, 5.0]),
    (6.0, 8.0, "finger up to the knuckle", [20.0, 15.0, 5.0]),
    (8.0, 10.0, "finger up to the knuckle", [80.0, 25.0, 20.0]),
    (10.0, 12.0, "finger up to the knuckle", [100.0, 80.0, 80.0]),
    (12.0, 20.0, "finger up to the knuckle", [120.0, 120.0, 120.0]),
    (20.0, 30.0, "hand", [850.0, 120.0, 120.0]),
    (30.0, 40.0, "arm up to the shoulder", [850.0, 200.0, 120.0]),
    (40.0, 120.0, "arm up to the shoulder", [850.0, 850.0, 850.0]),
];

/// A safety distance for reaching through an opening.
#[derive(Clone, Debug, PartialEq)]
pub struct ReachThrough {
    /// The safety distance, m.
    pub distance: f64,
    /// What reaches through.
    pub body_part: &'static str,
    /// The table row, as text.
    pub row: String,
}

/// ISO 13857 Table 4's safety distance for `opening` of size `size` (m); `slot_length` (m), if
/// given, applies the table's note: a slot of 20–30 mm no longer than 65 mm stops the thumb and
/// 200 mm suffices.
pub fn iso13857(opening: Opening, size: f64, slot_length: Option<f64>) -> Result<ReachThrough, StandardError> {
    let e = size / MM;
    check(e.is_finite() && e > 0.0, "size_mm", "an opening size > 0", e)?;
    check(
        e <= 120.0,
        "size_mm",
        "at most 120 mm: larger openings admit more than an arm (ISO 13857 Table 4 stops there; see its reaching-over and lower-limb tables)",
        e,
    )?;
    let row = TABLE_4.iter().find(|r| e > r.0 && e <= r.1).expect("the rows cover (0, 120] mm");
    let column = match opening {
        Opening::Slot => 0,
        Opening::Square => 1,
        Opening::Round => 2,
    };
    let mut distance = row.3[column];
    let mut text = format!("{} < e ≤ {} mm ({}): slot ≥ {}, square ≥ {}, round ≥ {} mm", row.0, row.1, row.2, row.3[0], row.3[1], row.3[2]);
    if let (Opening::Slot, Some(length)) = (opening, slot_length) {
        let l = length / MM;
        check(l.is_finite() && l >= e, "slot_length_mm", "a slot length ≥ its width", l)?;
        if row.0 == 20.0 && l <= 65.0 {
            distance = 200.0;
            text.push_str(&format!("; the slot is {l:.0} mm ≤ 65 mm long: the thumb stops the hand, 200 mm"));
        }
    }
    Ok(ReachThrough { distance: distance * MM, body_part: row.2, row: text })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curtain(d_mm: f64, t: f64) -> MinimumDistance {
        iso13855(Device::LightCurtain { resolution: d_mm * MM }, t, Approach::Normal, None).unwrap()
    }

    fn close(a: f64, b_mm: f64) -> bool {
        (a / MM - b_mm).abs() < 1e-9
    }

    #[test]
    fn light_curtain_branches() {
        // SICK miniTwin4 operating instructions' example: T = 290 + 30 ms, d = 14 mm: 640 mm
        // with 2000 mm/s, recomputed to 512 mm with 1600 mm/s.
        let s = curtain(14.0, 0.32);
        assert!(close(s.distance, 512.0) && s.k == 1.6 && s.c == 0.0, "{s:?}");
        // Under 500 mm stays with 2000 mm/s: 30 mm, T = 0.1 s: 200 + 128 = 328 mm.
        let s = curtain(30.0, 0.1);
        assert!(close(s.distance, 328.0) && s.k == 2.0 && close(s.c, 128.0));
        // The least distance: 100 mm.
        let s = curtain(14.0, 0.02);
        assert!(close(s.distance, 100.0), "{s:?}");
        // Recomputed below 500 mm: 500 mm (2000 × 0.26 = 520 > 500; 1600 × 0.26 = 416).
        let s = curtain(14.0, 0.26);
        assert!(close(s.distance, 500.0), "{s:?}");
        // C is not negative below 14 mm.
        assert_eq!(curtain(10.0, 0.1).c, 0.0);
        // Above 40 mm: 1600 T + 850.
        let s = curtain(50.0, 0.2);
        assert!(close(s.distance, 1170.0) && close(s.c, 850.0));
        assert!(iso13855(Device::LightCurtain { resolution: 0.08 }, 0.2, Approach::Normal, None).is_err());
    }

    #[test]
    fn beams_two_hand_parallel_and_laser() {
        let t = 0.25;
        for beams in [2, 3, 4] {
            assert!(close(iso13855(Device::MultiBeam { beams }, t, Approach::Normal, None).unwrap().distance, 1250.0));
        }
        assert!(iso13855(Device::MultiBeam { beams: 5 }, t, Approach::Normal, None).is_err());
        assert!(close(iso13855(Device::SingleBeam, t, Approach::Normal, None).unwrap().distance, 1600.0));
        assert!(close(iso13855(Device::TwoHand, t, Approach::Normal, None).unwrap().distance, 650.0));
        // Parallel: H = 500 mm → C = 1000 mm; H = 1000 mm → 800 mm, raised to 850.
        let p = |h: f64, d: f64| iso13855(Device::LightCurtain { resolution: d * MM }, t, Approach::Parallel, Some(h * MM));
        assert!(close(p(500.0, 30.0).unwrap().distance, 1400.0));
        let high = p(1000.0, 30.0).unwrap();
        assert!(close(high.c, 850.0) && close(high.distance, 1250.0));
        // d ≤ H/15 + 50: at H = 300 mm at most 70 mm.
        assert!(p(300.0, 70.0).is_ok() && p(300.0, 71.0).is_err());
        assert!(p(1100.0, 30.0).is_err());
        assert!(iso13855(Device::TwoHand, t, Approach::Parallel, Some(0.5)).is_err());
        // The laser AOPD: the ram's travel at its closing speed over T.
        let l = iso13855(Device::LaserAopd { closing_speed: 0.2 }, 0.06, Approach::Normal, None).unwrap();
        assert!(close(l.distance, 12.0));
        assert!(iso13855(Device::TwoHand, -1.0, Approach::Normal, None).is_err());
    }

    #[test]
    fn every_row_of_table_4() {
        // Each row at its upper bound and just above its lower bound, each shape.
        for (lo, hi, part, distances) in TABLE_4 {
            for (k, opening) in [Opening::Slot, Opening::Square, Opening::Round].into_iter().enumerate() {
                for e in [hi, lo + 0.01] {
                    let r = iso13857(opening, e * MM, None).unwrap();
                    assert!(close(r.distance, distances[k]) && r.body_part == part, "{opening:?} {e} mm: {r:?}");
                }
            }
        }
        // The thumb note: a 25 mm slot 60 mm long needs 200 mm, 80 mm long 850 mm.
        assert!(close(iso13857(Opening::Slot, 0.025, Some(0.06)).unwrap().distance, 200.0));
        assert!(close(iso13857(Opening::Slot, 0.025, Some(0.08)).unwrap().distance, 850.0));
        assert!(iso13857(Opening::Square, 0.13, None).is_err() && iso13857(Opening::Round, 0.0, None).is_err());
    }
}
