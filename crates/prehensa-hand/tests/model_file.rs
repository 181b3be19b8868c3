//! The model file: the default reproduces the thesis's tables; malformed files are refused with
//! every problem named.

use prehensa_hand::hand::DEFAULT_MODEL_TOML;
use prehensa_hand::model_file::{parse_hand_spec, write_hand_spec};
use prehensa_hand::{Finger, Hand, Side};

#[test]
fn default_hand_reproduces_table_iii_3_exactly() {
    // Table III.3 (mm): proximal, middle, distal; the thumb has no middle phalanx.
    let table: [(Finger, &[f64]); 5] = [
        (Finger::Thumb, &[52.0, 22.0]),
        (Finger::Index, &[54.0, 31.5, 21.4]),
        (Finger::Middle, &[58.7, 37.5, 23.8]),
        (Finger::Ring, &[53.8, 36.4, 23.6]),
        (Finger::Little, &[45.0, 25.8, 20.5]),
    ];
    let totals = [74.0, 107.0, 120.0, 113.8, 91.3];
    let hand = Hand::default_hand(Side::Right);
    for ((finger, lengths), total) in table.iter().zip(totals) {
        let segs = &hand.spec().finger(*finger).segments;
        // The thumb's first segment is its metacarpal, outside the table.
        let phalanges: Vec<f64> = if *finger == Finger::Thumb { segs[1..].to_vec() } else { segs.to_vec() }.iter().map(|s| s.length * 1e3).collect();
        for (got, want) in phalanges.iter().zip(lengths.iter()) {
            assert!((got - want).abs() < 1e-9, "{finger:?}: {got} mm vs {want} mm");
        }
        // The table's totals are rounded (index: 54 + 31.5 + 21.4 = 106.9, printed 107).
        let sum: f64 = phalanges.iter().sum();
        assert!((sum - total).abs() <= 0.1 + 1e-9, "{finger:?}: {sum} vs total {total}");
        // And the built model places the fingertip at that distance along the extended finger.
        let q = vec![0.0; 20];
        let fk = hand.forward_kinematics(&q).unwrap();
        let pose = |n: &str| fk.iter().find(|(name, _)| name == n).unwrap().1.translation;
        let first = if *finger == Finger::Thumb { "thumb_proximal".to_string() } else { format!("{}_proximal", finger.name()) };
        let dist = (pose(&format!("{}_tip", finger.name())) - pose(&first)).norm() * 1e3;
        assert!((dist - sum).abs() < 1e-9, "{finger:?}: base-to-tip {dist} mm");
    }
}

#[test]
fn default_joint_limits_are_table_iii_2() {
    let hand = Hand::default_hand(Side::Right);
    let names = hand.joint_names();
    let limits = hand.joint_limits();
    let deg = |name: &str| {
        let i = names.iter().position(|n| n == name).unwrap();
        (limits[i].0.to_degrees(), limits[i].1.to_degrees())
    };
    let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9;
    assert!(close(deg("thumb_cmc_flex"), (-25.0, 120.0)));
    assert!(close(deg("thumb_cmc_abd"), (0.0, 35.0)));
    assert!(close(deg("thumb_mcp"), (10.0, 90.0)));
    assert!(close(deg("thumb_ip"), (0.0, 65.0)));
    assert!(close(deg("index_mcp_abd"), (-30.0, 30.0)));
    assert!(close(deg("middle_mcp_abd"), (0.0, 0.0)));
    for f in ["little", "ring"] {
        assert!(close(deg(&format!("{f}_mcp_abd")), (-15.0, 15.0)));
    }
    for f in ["index", "middle", "ring", "little"] {
        assert!(close(deg(&format!("{f}_mcp_flex")), (0.0, 90.0)));
        assert!(close(deg(&format!("{f}_pip")), (0.0, 110.0)));
        assert!(close(deg(&format!("{f}_dip")), (0.0, 65.0)));
    }
    assert_eq!(names.len(), 20);
}

#[test]
fn written_model_reads_back() {
    let spec = parse_hand_spec(DEFAULT_MODEL_TOML, "default").unwrap();
    let again = parse_hand_spec(&write_hand_spec(&spec), "written").unwrap();
    for (a, b) in spec.fingers.iter().zip(&again.fingers) {
        assert!((a.base_position - b.base_position).norm() < 1e-12);
        for (sa, sb) in a.segments.iter().zip(&b.segments) {
            assert!((sa.length - sb.length).abs() < 1e-12);
        }
        for (la, lb) in a.limits.iter().zip(&b.limits) {
            assert!((la.0 - lb.0).abs() < 1e-12 && (la.1 - lb.1).abs() < 1e-12);
        }
    }
}

fn problems_of(text: &str) -> Vec<(String, String)> {
    let err = parse_hand_spec(text, "models/broken.toml").expect_err("the file is malformed");
    let shown = err.to_string();
    assert!(shown.starts_with("models/broken.toml: "), "the message names the file: {shown}");
    err.problems.into_iter().map(|p| (p.field, p.message)).collect()
}

#[test]
fn missing_field_is_named() {
    let text = DEFAULT_MODEL_TOML.replace("length_mm = 100.6\n", "");
    let problems = problems_of(&text);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].0, "palm.length_mm");
    assert!(problems[0].1.contains("missing"));
}

#[test]
fn negative_length_is_named() {
    let text = DEFAULT_MODEL_TOML.replace("length_mm = 31.5,", "length_mm = -31.5,");
    let problems = problems_of(&text);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].0, "index.middle.length_mm");
    assert!(problems[0].1.contains("positive") && problems[0].1.contains("-31.5"), "{:?}", problems[0]);
}

#[test]
fn inverted_limits_are_named() {
    let text = DEFAULT_MODEL_TOML.replace("mcp = [10, 90]", "mcp = [90, 10]");
    let problems = problems_of(&text);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].0, "thumb.limits_deg.mcp");
    assert!(problems[0].1.contains("above"));
}

#[test]
fn unknown_key_is_named() {
    let text = DEFAULT_MODEL_TOML.replace("[ring]\n", "[ring]\nnail_length_mm = 3\n");
    let problems = problems_of(&text);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].0, "ring.nail_length_mm");
    assert!(problems[0].1.contains("unknown key"));
}

#[test]
fn every_problem_is_reported_at_once() {
    let text = DEFAULT_MODEL_TOML
        .replace("length_mm = 100.6\n", "")
        .replace("length_mm = 31.5,", "length_mm = -31.5,")
        .replace("mcp = [10, 90]", "mcp = [90, 10]")
        .replace("[ring]\n", "[ring]\nnail_length_mm = 3\n")
        .replace("side = \"right\"", "side = \"up\"")
        .replace(
            "bone_radius_mm = 4.0, flesh_radius_mm = 8.8 }\ndistal = { length_mm = 20.5",
            "bone_radius_mm = 9.0, flesh_radius_mm = 8.8 }\ndistal = { length_mm = 20.5",
        )
        .replace("dip = [0, 65]    # up to 90", "dip = \"sixty-five\"    # up to 90");
    let fields: Vec<String> = problems_of(&text).into_iter().map(|p| p.0).collect();
    for want in [
        "palm.length_mm",
        "index.middle.length_mm",
        "thumb.limits_deg.mcp",
        "ring.nail_length_mm",
        "side",
        "little.middle.bone_radius_mm",
        "index.limits_deg.dip",
    ] {
        assert!(fields.iter().any(|f| f == want), "{want} not in {fields:?}");
    }
    assert_eq!(fields.len(), 7, "{fields:?}");
}

#[test]
fn syntax_errors_and_missing_files_are_reported() {
    let problems = problems_of("name = \"x\"\n[palm\n");
    assert_eq!(problems[0].0, "(syntax)");
    let err = Hand::load(std::path::Path::new("models/does-not-exist.toml"), None).unwrap_err().to_string();
    assert!(err.contains("models/does-not-exist.toml") && err.contains("cannot read"), "{err}");
}

/// The default file with one section's text replaced.
fn edited(old: &str, new: &str) -> String {
    assert!(DEFAULT_MODEL_TOML.contains(old), "default file lacks {old:?}");
    DEFAULT_MODEL_TOML.replacen(old, new, 1)
}

#[test]
fn finger_pads_are_placed_and_sized_by_the_file() {
    use prehensa_hand::spec::{FingerPadSpec, PadsSpec};
    let default = Hand::default_hand(Side::Right);
    // The default file writes every finger pad out; they are the thesis's rule on its segments.
    let derived = PadsSpec::derived_finger_pads(&default.spec().fingers);
    for (f, (given, rule)) in default.spec().pads.fingers.iter().zip(&derived).enumerate() {
        for (s, (g, d)) in given.iter().zip(rule).enumerate() {
            match (g, d) {
                (Some(FingerPadSpec::Pulp { centre: c1, semi_axes: a1 }), Some(FingerPadSpec::Pulp { centre: c2, semi_axes: a2 })) => {
                    assert!((c1 - c2).norm() < 1e-12 && (a1 - a2).norm() < 1e-12)
                }
                (Some(FingerPadSpec::Shell { start: s1, length: l1, .. }), Some(FingerPadSpec::Shell { start: s2, length: l2, .. })) => {
                    assert!((s1 - s2).abs() < 1e-12 && (l1 - l2).abs() < 1e-12)
                }
                (None, None) => {}
                other => panic!("finger {f} segment {s}: {other:?}"),
            }
        }
    }
    // Doubling the index pulp's semi-axes in the file gives a pulp of 8 times the volume; a
    // segment set to "none" loses its pad.
    let pulp_volume = |hand: &Hand| hand.pads().unwrap().iter().find(|p| p.name == "index_distal_pad").map(|p| p.mesh.volume());
    let text = edited(
        "[pads.index.distal]\nkind = \"pulp\"\ncentre_mm = [11.77, 0, -1.53]\nsemi_axes_mm = [11.77, 8.835, 7.905]",
        "[pads.index.distal]\nkind = \"pulp\"\ncentre_mm = [11.77, 0, -1.53]\nsemi_axes_mm = [23.54, 17.67, 15.81]",
    );
    let shell = "[pads.little.middle]\nkind = \"shell\"\nstart_mm = 2.58\nlength_mm = 20.64\ninner_radius_mm = 4\nouter_radius_mm = 8.8\narc_deg = 180";
    assert!(text.contains(shell));
    let text = text.replacen(shell, "[pads.little.middle]\nkind = \"none\"", 1);
    let spec = parse_hand_spec(&text, "edited.toml").unwrap();
    let hand = Hand::from_spec(spec, Side::Right);
    let ratio = pulp_volume(&hand).unwrap() / pulp_volume(&default).unwrap();
    assert!((ratio - 8.0).abs() < 1e-9, "volume ratio {ratio}");
    assert!(hand.pads().unwrap().iter().all(|p| p.name != "little_middle_pad"));
    assert_eq!(hand.pads().unwrap().len(), default.pads().unwrap().len() - 1);
}

#[test]
fn bad_finger_pads_are_named() {
    let shell = "[pads.index.proximal]\nkind = \"shell\"\nstart_mm = 5.4\nlength_mm = 43.2\ninner_radius_mm = 5.2\nouter_radius_mm = 11.5\narc_deg = 180";
    let cases = [
        (shell.replace("outer_radius_mm = 11.5", "outer_radius_mm = 4"), "pads.index.proximal.outer_radius_mm"),
        (shell.replace("arc_deg = 180", "arc_deg = 400"), "pads.index.proximal.arc_deg"),
        (shell.replace("kind = \"shell\"", "kind = \"blob\""), "pads.index.proximal.kind"),
        (shell.replace("length_mm = 43.2\n", ""), "pads.index.proximal.length_mm"),
    ];
    for (replacement, field) in cases {
        let problems = problems_of(&edited(shell, &replacement));
        assert!(problems.iter().any(|(f, _)| f == field), "{field}: {problems:?}");
    }
    // A pulp moved off its bone is refused when the pads are built (nothing would hold it).
    let floating = edited("centre_mm = [11.77, 0, -1.53]", "centre_mm = [11.77, 0, -30]");
    let hand = Hand::from_spec(parse_hand_spec(&floating, "floating.toml").unwrap(), Side::Right);
    let e = hand.pads().unwrap_err().to_string();
    assert!(e.contains("index_distal") && e.contains("bone"), "{e}");
}

#[test]
fn a_pad_modulus_is_calibrated_from_a_force_depth_curve() {
    use prehensa_hand::pads::{calibrate_pad, pad_compression};
    // The linear model's force at imposed depths is proportional to E: a curve of a pulp of
    // 100 kPa gives back 100 kPa from the default (70 kPa), with no misfit.
    let default = Hand::default_hand(Side::Right);
    let stiffer =
        Hand::from_spec(parse_hand_spec(&edited("material = \"human\"\n", "material = \"human\"\nyoung_kpa = 100\n"), "stiffer.toml").unwrap(), Side::Right);
    assert_eq!(stiffer.spec().pads.young, Some(1e5));
    let depths = [0.5e-3, 1e-3, 1.5e-3, 2e-3, 2.5e-3];
    let measured: Vec<f64> = pad_compression(&stiffer, Finger::Index, "distal", &depths, 0.0).unwrap().iter().map(|p| p.force).collect();
    let fit = calibrate_pad(&default, Finger::Index, "distal", &depths, &measured, 0.0).unwrap();
    assert!((fit.young - 1e5).abs() < 1e-6 * 1e5, "{fit:?}");
    assert!(fit.rms_log_error < 1e-9 && fit.max_relative_error < 1e-9, "{fit:?}");
    // A curve stiffening faster than the model (forces ∝ d²·⁵) leaves a misfit the fit reports.
    let stiffening: Vec<f64> = depths.iter().map(|d| 4.0 * (d / 2.5e-3f64).powf(2.5)).collect();
    let fit = calibrate_pad(&default, Finger::Index, "distal", &depths, &stiffening, 0.0).unwrap();
    assert!(fit.rms_log_error > 0.1 && fit.max_relative_error > 0.2, "{fit:?}");
    assert!(calibrate_pad(&default, Finger::Index, "distal", &depths, &measured[..2], 0.0).is_err());
    assert!(problems_of(&edited("material = \"human\"\n", "material = \"human\"\nyoung_kpa = -3\n")).iter().any(|(f, _)| f == "pads.young_kpa"));
}
