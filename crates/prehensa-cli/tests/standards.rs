//! `prehensa iso13855` and `prehensa iso13857` from the command line: JSON numbers from the
//! standards, errors named.

mod common;

use common::{json, prehensa};

#[test]
fn minimum_distances_as_json() {
    // SICK's worked example: 14 mm, T = 0.32 s → 512 mm.
    let v = json(&["iso13855", "--device", "light-curtain", "--resolution-mm", "14", "--response-s", "0.32", "--json"]);
    assert!((v["distance_mm"].as_f64().unwrap() - 512.0).abs() < 1e-9 && v["k_mm_s"] == 1600.0, "{v}");
    assert!(v["steps"].as_array().unwrap().len() >= 3);
    let v = json(&["iso13855", "--device", "two-hand", "--response-s", "0.25", "--json"]);
    assert!((v["distance_mm"].as_f64().unwrap() - 650.0).abs() < 1e-9);
    let v = json(&["iso13857", "--opening", "square", "--size-mm", "35", "--json"]);
    assert!((v["distance_mm"].as_f64().unwrap() - 200.0).abs() < 1e-9 && v["body_part"] == "arm up to the shoulder", "{v}");
}

#[test]
fn bad_inputs_are_named() {
    let out = prehensa(&["iso13855", "--device", "multi-beam", "--beams", "6", "--response-s", "0.2"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("beams"));
    let out = prehensa(&["iso13857", "--opening", "slot", "--size-mm", "150"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("size_mm"));
}
