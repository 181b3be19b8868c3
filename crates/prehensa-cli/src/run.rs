//! `prehensa run [SCENARIO] [--out DIR]`: the main job — a press-brake trial from a scenario
//! file (the bundled default without one), with progress on the terminal, then
//! `DIR/summary.json` and `DIR/report.html`.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use prehensa_press::scenario::{load_scenario, parse_scenario, Scenario};
use prehensa_press::trial::{run_trial, summary_json};

/// The bundled default scenario, compiled in (its machine is the bundled default machine).
const DEFAULT_SCENARIO: &str = include_str!("../../../scenarios/careful-three-bends.toml");

/// Arguments of `prehensa run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The scenario file (TOML, docs/scenarios.md); the bundled `scenarios/careful-three-bends.toml` if absent.
    scenario: Option<PathBuf>,
    /// Folder for summary.json and report.html.
    #[arg(long, default_value = "out/trial")]
    out: PathBuf,
    /// No progress lines.
    #[arg(long)]
    quiet: bool,
}

/// The bundled default scenario.
pub fn bundled_scenario() -> Result<Scenario> {
    Ok(parse_scenario(DEFAULT_SCENARIO, "scenarios/careful-three-bends.toml (bundled)", Path::new("scenarios"))?)
}

pub fn run(args: RunArgs) -> Result<()> {
    let scenario = match &args.scenario {
        Some(path) => load_scenario(path)?,
        None => bundled_scenario()?,
    };
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    println!("Scenario '{}': {}", scenario.name, scenario.description.trim());
    println!("  machine: {} — {}", scenario.machine.name, scenario.machine_source);
    println!(
        "  part: {:.0} × {:.0} × {:.1} mm, {} bend(s); operator carefulness {:.2}, seed {}",
        scenario.part.width * 1e3,
        scenario.part.depth * 1e3,
        scenario.part.thickness * 1e3,
        scenario.programme.len(),
        scenario.operator.params.carefulness,
        scenario.seed
    );
    let quiet = args.quiet;
    let result = run_trial(&scenario, |p| {
        if !quiet {
            print!(
                "\r  t = {:5.2} / {:.1} s   bends {}/{}   real-time factor {:4.2}   operator: {:<24}",
                p.time, p.duration, p.bends_done, p.bends, p.real_time_factor, p.stage
            );
            let _ = std::io::stdout().flush();
        }
    })?;
    if !quiet {
        println!();
    }
    let summary = summary_json(&scenario, &result);
    let summary_path = args.out.join("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary)? + "\n").with_context(|| format!("writing {}", summary_path.display()))?;
    let report_path = args.out.join("report.html");
    std::fs::write(&report_path, crate::trial_report::html(&scenario, &result, &summary)).with_context(|| format!("writing {}", report_path.display()))?;
    for (i, b) in result.bends.iter().enumerate() {
        println!("  bend {}: {b}", i + 1);
    }
    for c in &result.device_checks {
        println!("  device check {}: {} — {}", c.device, if c.passed { "pass" } else { "FAIL" }, c.detail);
    }
    for trip in &result.trips {
        println!("  {trip}");
    }
    for e in &result.events {
        println!("  {e}");
    }
    println!(
        "  sheet dropped: {}; smallest fingertip distance to the danger zone {:.1} mm; real-time factor {:.2} (median step {:.0} µs)",
        if result.sheet_dropped { "yes" } else { "no" },
        result.smallest_fingertip_distance() * 1e3,
        result.real_time_factor(),
        result.step_median * 1e6
    );
    println!("  {}", prehensa_press::trial::verdict(&result));
    println!("Summary: {}\nReport: {}", summary_path.display(), report_path.display());
    Ok(())
}
