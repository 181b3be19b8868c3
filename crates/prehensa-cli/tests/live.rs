//! A trial driven live over VRPN: the in-repo server's tracker jumps a metre a millisecond and
//! its glove channels run far past any joint's range, so the guard refuses nearly all of it; the
//! trial runs in real time, the hands never fly off, and the summary counts what was refused.

mod common;

use prehensa_io::vrpn::server::{ServerConfig, VrpnServer};

#[test]
fn live_devices_drive_a_trial_through_the_guard() {
    let dir = std::env::temp_dir().join(format!("prehensa-live-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let server = VrpnServer::start("127.0.0.1:0", ServerConfig { analog: Some(("Glove0".into(), 5)), ..ServerConfig::default() }).unwrap();
    let port = server.port();
    let scenario = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/careful-single-bend.toml");
    let text = std::fs::read_to_string(&scenario).unwrap().replace("duration_s = 11.0", "duration_s = 1.0");
    let short = dir.join("short.toml");
    std::fs::write(&short, text).unwrap();
    let calibration = dir.join("glove.toml");
    std::fs::write(&calibration, "glove = \"flex-5\"\ngains_rad = [0.01, 0.01, 0.01, 0.01, 0.01]\noffsets = [0, 0, 0, 0, 0]\n").unwrap();
    let out = dir.join("out");
    let run = common::prehensa(&[
        "run",
        &short.display().to_string(),
        "--input",
        &format!("vrpn://Tracker0@127.0.0.1:{port}"),
        "--glove",
        &format!("vrpn://Glove0@127.0.0.1:{port}"),
        "--glove-calibration",
        &calibration.display().to_string(),
        "--no-db",
        "--quiet",
        "--out",
        &out.display().to_string(),
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let input = &summary["input"];
    let palm = &input["right"]["palm"];
    // The first report is taken; the rest jump a metre per millisecond and are refused.
    assert!(palm["accepted"].as_u64().unwrap() >= 1, "{input}");
    assert!(palm["jumps"].as_u64().unwrap() > 100, "{input}");
    // The glove's first channel counts up: its thumb soon goes past any limit and is refused.
    let joints = &input["right"]["joints"];
    assert!(joints["accepted"].as_u64().unwrap() >= 1 && joints["out_of_range"].as_u64().unwrap() > 100, "{input}");
    assert_eq!(input["tracker"]["errors"], 0);
    assert!(summary["simulated_s"].as_f64().unwrap() >= 0.99);
    // Real time: the run took at least its simulated second.
    assert!(summary["real_time_factor"].as_f64().unwrap() <= 1.05, "{}", summary["real_time_factor"]);
    assert_eq!(summary["sheet_dropped"], false);
    server.stop();

    // The live session recorded, then replayed without the devices: the same trial.
    let session = dir.join("session.jsonl").display().to_string();
    let server = VrpnServer::start("127.0.0.1:0", ServerConfig { analog: Some(("Glove0".into(), 5)), ..ServerConfig::default() }).unwrap();
    let live = |extra: &[&str], out: &std::path::Path| {
        let mut args = vec!["run".to_string(), short.display().to_string(), "--no-db".into(), "--quiet".into(), "--out".into(), out.display().to_string()];
        args.extend(extra.iter().map(|s| s.to_string()));
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let run = common::prehensa(&refs);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let mut s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        for key in ["step_time_us", "real_time_factor", "input"] {
            s.as_object_mut().unwrap().remove(key);
        }
        s
    };
    let tracker = format!("vrpn://Tracker0@127.0.0.1:{}", server.port());
    let recorded = live(&["--input", &tracker, "--record", &session], &dir.join("recorded"));
    server.stop();
    let replayed = live(&["--replay", &session], &dir.join("replayed"));
    assert_eq!(replayed, recorded);
}
