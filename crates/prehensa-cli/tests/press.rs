//! `prehensa press …` from the outside: the JSON of a bend and its inverse, the refusals.

mod common;

use common::{json, prehensa};

#[test]
fn bend_depth_and_angle_round_trip() {
    let base = ["press", "bend", "--die-opening-mm", "16", "--thickness-mm", "2", "--inner-radius-mm", "2.5", "--shoulder-radius-mm", "2", "--json"];
    let mut by_angle = base.to_vec();
    by_angle.extend(["--angle-deg", "120", "--uts-mpa", "420", "--length-mm", "1000"]);
    let a = json(&by_angle);
    let depth = a["depth_mm"].as_f64().unwrap();
    // 1.42 · 420 · 1 m · 2² / 16 = 149.1 kN.
    assert!((a["force_kN"].as_f64().unwrap() - 149.1).abs() < 1e-9);
    let depth_text = format!("{depth}");
    let mut by_depth = base.to_vec();
    by_depth.extend(["--depth-mm", &depth_text]);
    let b = json(&by_depth);
    assert!((b["angle_deg"].as_f64().unwrap() - 120.0).abs() < 1e-9, "{b}");
}

#[test]
fn unreachable_bend_and_bad_machine_are_refused() {
    let out = prehensa(&["press", "bend", "--die-opening-mm", "16", "--thickness-mm", "2", "--inner-radius-mm", "2.5", "--angle-deg", "60"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("outside the reachable"));
    let dir = std::env::temp_dir().join(format!("prehensa-press-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad-machine.toml");
    let text = include_str!("../../../models/press-brake-default.toml").replace("opening_mm = 16", "opening_mm = \"wide\"").replace("response_ms = 10", "");
    std::fs::write(&file, text).unwrap();
    let out = prehensa(&["press", "check", file.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("bad-machine.toml") && err.contains("die.opening_mm") && err.contains("ram.stopping.response_ms"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_default_machine_checks() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/press-brake-default.toml");
    let out = prehensa(&["press", "check", file]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && text.contains("stopping from 200 mm/s: 8.00 mm in 70 ms"), "{text}");
}
