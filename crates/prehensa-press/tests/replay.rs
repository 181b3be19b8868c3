//! A trial recorded (the operator's every step written out and read back) and replayed gives
//! the very same trial: summary and events bit for bit.

use std::path::Path;

use prehensa_press::operator_recording::{read_recording, write_recording};
use prehensa_press::scenario::parse_scenario;
use prehensa_press::trial::{run_trial_with, summary_json, OperatorSource};

/// The summary without what depends on the machine's speed.
fn outcome(mut summary: serde_json::Value) -> serde_json::Value {
    for key in ["step_time_us", "real_time_factor"] {
        summary.as_object_mut().unwrap().remove(key);
    }
    summary
}

#[test]
fn a_recorded_trial_replays_bit_for_bit() {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    // The careless operator on the unguarded press, up to just after the injury.
    let text = std::fs::read_to_string(folder.join("careless-unguarded-injury.toml")).unwrap().replace("duration_s = 15.0", "duration_s = 4.2");
    let scenario = parse_scenario(&text, "careless-unguarded-injury (4.2 s)", &folder).unwrap();
    let (recorded, frames) = run_trial_with(&scenario, OperatorSource::Recorded, |_| {}).unwrap();
    assert!(!recorded.events.is_empty(), "the recorded trial has its injury");
    let mut file = Vec::new();
    write_recording(&mut file, &scenario.name, scenario.seed, ["right", "left"], &frames).unwrap();
    let (name, seed, read) = read_recording(&file[..], "session.jsonl").unwrap();
    assert_eq!((name.as_str(), seed, read.len()), (scenario.name.as_str(), scenario.seed, frames.len()));
    assert_eq!(read, frames, "the file reads back to the same frames");
    let (replayed, _) = run_trial_with(&scenario, OperatorSource::Replay(read), |_| {}).unwrap();
    assert_eq!(outcome(summary_json(&scenario, &replayed)), outcome(summary_json(&scenario, &recorded)));
    assert_eq!(format!("{:?}", replayed.events), format!("{:?}", recorded.events));
    assert_eq!(replayed.timeline, recorded.timeline);
}

#[test]
fn a_bad_recording_line_is_named() {
    let good = "{\"format\":\"prehensa-operator-recording\",\"version\":1,\"scenario\":\"s\",\"seed\":0}\n";
    let bad = format!("{good}{{\"t\":0.0,\"hands\":[{{\"palm\":[1,0,0,0,0,1,0,0,0,0,1,0],\"q\":[0]}}],\"run\":false,\"emergency\":false,\"reset\":false,\"carrying\":false,\"done\":false}}\n");
    let e = read_recording(bad.as_bytes(), "s.jsonl").unwrap_err().to_string();
    assert!(e.starts_with("s.jsonl:2:") && e.contains("hands[0].q"), "{e}");
    let e = read_recording("{\"format\":\"other\"}\n".as_bytes(), "o.jsonl").unwrap_err().to_string();
    assert!(e.starts_with("o.jsonl:1:"), "{e}");
}
