//! The database from the command line: a run stores its trial, the report rebuilt from the
//! database is the run's own, situations import and export, trials list, compare and delete;
//! a run killed with SIGKILL leaves a sound file without a partial trial; a read-only file is
//! named, not a panic.

mod common;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use common::prehensa;
use prehensa_press::database::Database;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("prehensa-clidb-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn scenario(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name).display().to_string()
}

/// The careful single bend cut to `seconds`, written into `dir`.
fn short_scenario(dir: &Path, seconds: f64) -> String {
    let text = std::fs::read_to_string(scenario("careful-single-bend.toml")).unwrap().replace("duration_s = 11.0", &format!("duration_s = {seconds}"));
    let path = dir.join(format!("short-{seconds}.toml"));
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

fn ok(args: &[&str]) -> String {
    let out = prehensa(args);
    assert!(out.status.success(), "prehensa {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn a_run_is_stored_and_its_report_rebuilt_from_the_database() {
    let dir = temp("run");
    let db = dir.join("s.db").display().to_string();
    let run_dir = dir.join("run").display().to_string();
    let short = short_scenario(&dir, 0.4);
    let printed = ok(&["run", &short, "--db", &db, "--out", &run_dir, "--quiet"]);
    assert!(printed.contains("stored as trial 1"), "{printed}");
    let rebuilt = dir.join("rebuilt").display().to_string();
    ok(&["report", "1", "--db", &db, "--out", &rebuilt]);
    let a = std::fs::read(Path::new(&run_dir).join("report.html")).unwrap();
    let b = std::fs::read(Path::new(&rebuilt).join("report.html")).unwrap();
    assert!(a == b, "the rebuilt report differs from the run's");
    assert_eq!(std::fs::read(Path::new(&run_dir).join("summary.json")).unwrap(), std::fs::read(Path::new(&rebuilt).join("summary.json")).unwrap());

    // A second trial of the same situation, then list, compare, show, delete.
    ok(&["run", &short, "--db", &db, "--out", &run_dir, "--quiet"]);
    let list = ok(&["trials", "list", "--db", &db]);
    assert_eq!(list.lines().count(), 2, "{list}");
    let compare = ok(&["trials", "compare", "1", "2", "--db", &db]);
    assert!(compare.contains("peak R") && compare.contains("trial 2"), "{compare}");
    let shown = common::json(&["trials", "show", "2", "--db", &db]);
    assert_eq!(shown["trial_id"], 2);
    ok(&["trials", "delete", "1", "--db", &db]);
    let missing = prehensa(&["trials", "show", "1", "--db", &db]);
    assert!(!missing.status.success() && String::from_utf8_lossy(&missing.stderr).contains("no trial 1"));
    assert_eq!(ok(&["trials", "list", "--db", &db]).lines().count(), 1);
}

#[test]
fn situations_import_list_export_and_run_from_the_database() {
    let dir = temp("situations");
    let db = dir.join("s.db").display().to_string();
    ok(&["situations", "import", &scenario("careless-laser-guarded.toml"), "--db", &db]);
    let list = ok(&["situations", "list", "--db", &db]);
    assert!(list.contains("careless-laser-guarded") && list.contains("laser AOPD"), "{list}");
    let out = dir.join("exported.toml").display().to_string();
    ok(&["situations", "export", "careless-laser-guarded", "--out", &out, "--db", &db]);
    assert!(std::fs::read_to_string(&out).unwrap().contains("[machine"));
    // A stored situation runs by name (cut short through an exported copy).
    let text = std::fs::read_to_string(&out).unwrap().replace("duration_s = 15.0", "duration_s = 0.2");
    std::fs::write(&out, text).unwrap();
    let printed = ok(&["run", &out, "--db", &db, "--out", &dir.join("o").display().to_string(), "--quiet"]);
    assert!(printed.contains("careless-laser-guarded"), "{printed}");
    let missing = prehensa(&["situations", "export", "no-such-thing", "--db", &db]);
    assert!(!missing.status.success() && String::from_utf8_lossy(&missing.stderr).contains("no work situation \"no-such-thing\""));
}

#[test]
fn a_run_killed_mid_way_leaves_a_sound_file_without_its_trial() {
    let dir = temp("kill");
    let db_path = dir.join("s.db");
    let db = db_path.display().to_string();
    ok(&["run", &short_scenario(&dir, 0.2), "--db", &db, "--out", &dir.join("first").display().to_string(), "--quiet"]);
    let before = Database::open(&db_path).unwrap().trial_row_counts().unwrap();
    assert_eq!(before[0], 1);
    let long = scenario("careful-single-bend.toml");
    // Killed at different moments of the run: after the first, second and fourth progress lines.
    for progress_lines in [1usize, 2, 4] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_prehensa"))
            .args(["run", &long, "--db", &db, "--out", &dir.join("killed").display().to_string()])
            .env("RUST_BACKTRACE", "0")
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut stdout = child.stdout.take().unwrap();
        let (mut seen, mut buf) = (0usize, [0u8; 256]);
        while seen < progress_lines {
            let n = stdout.read(&mut buf).unwrap();
            assert!(n > 0, "the run ended before it was killed");
            seen += buf[..n].iter().filter(|b| **b == b'\r').count();
        }
        child.kill().unwrap(); // SIGKILL
        let status = child.wait().unwrap();
        assert!(!status.success());
        let opened = Database::open(&db_path).unwrap();
        assert_eq!(opened.integrity_check().unwrap(), "ok");
        assert_eq!(opened.trial_row_counts().unwrap(), before, "killed after {progress_lines} progress line(s)");
    }
}

#[test]
fn a_read_only_database_is_named_not_a_panic() {
    let dir = temp("readonly");
    let db_path = dir.join("s.db");
    let db = db_path.display().to_string();
    ok(&["trials", "list", "--db", &db]);
    let mut perms = std::fs::metadata(&db_path).unwrap().permissions();
    perms.set_readonly(true);
    std::fs::set_permissions(&db_path, perms.clone()).unwrap();
    let out = prehensa(&["run", &short_scenario(&dir, 0.1), "--db", &db, "--out", &dir.join("o").display().to_string(), "--quiet"]);
    #[allow(clippy::permissions_set_readonly_false)]
    perms.set_readonly(false);
    std::fs::set_permissions(&db_path, perms).unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the run went on with a read-only database");
    assert!(err.contains("read-only") && err.contains("s.db") && !err.contains("panicked"), "{err}");
    // Not a database at all.
    let bogus = dir.join("notes.db");
    std::fs::write(&bogus, "shopping list: milk, bread, and more than a hundred bytes of text so that sqlite reads a header").unwrap();
    let out = prehensa(&["trials", "list", "--db", &bogus.display().to_string()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("notes.db") && !err.contains("panicked"), "{err}");
}
