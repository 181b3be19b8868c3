//! `prehensa run [SCENARIO] [--out DIR]`: the main job — a press-brake trial from a scenario
//! file (the bundled default without one), with progress on the terminal, then
//! `DIR/summary.json` and `DIR/report.html`.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use prehensa_press::operator::{LEFT, RIGHT};
use prehensa_press::operator_recording::{read_recording, write_recording};
use prehensa_press::scenario::{load_scenario, parse_scenario, Scenario};
use prehensa_press::trial::{run_trial_with, summary_json, OperatorSource, Progress, Trial};
use std::cell::RefCell;
use std::rc::Rc;

use crate::database_commands::{stored_scenario, DbArg};

/// The bundled default scenario, compiled in (its machine is the bundled default machine).
const DEFAULT_SCENARIO: &str = include_str!("../../../scenarios/careful-three-bends.toml");

/// Arguments of `prehensa run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The scenario file (TOML, docs/scenarios.md), or `db:NAME` for a stored work situation;
    /// the bundled `scenarios/careful-three-bends.toml` if absent.
    scenario: Option<PathBuf>,
    /// Folder for summary.json and report.html.
    #[arg(long, default_value = "out/trial")]
    out: PathBuf,
    /// No progress lines.
    #[arg(long)]
    quiet: bool,
    /// Record the operator's every step (hand targets, pedal) to this file (JSON lines, docs/inputs.md).
    #[arg(long, conflicts_with = "replay")]
    record: Option<PathBuf>,
    /// Drive the hands and the pedal from a recording made with --record of the same scenario.
    #[arg(long)]
    replay: Option<PathBuf>,
    /// Drive the palms from a VRPN tracker, vrpn://NAME@HOST[:PORT] (sensor 0 the right, 1 the
    /// left; docs/inputs.md). The trial then runs in real time.
    #[arg(long)]
    input: Option<String>,
    /// Drive a hand's joints from a VRPN glove (analog device), vrpn://NAME@HOST[:PORT], through --glove-calibration.
    #[arg(long, requires = "glove_calibration")]
    glove: Option<String>,
    /// The glove's calibration file (prehensa calibrate-glove).
    #[arg(long)]
    glove_calibration: Option<PathBuf>,
    /// Which hand wears the glove.
    #[arg(long, default_value = "right")]
    glove_hand: String,
    /// The pedal from a VRPN analog device (channel 0: 0 off, 1 run, 2 emergency).
    #[arg(long)]
    pedal: Option<String>,
    /// The tracker's origin in the workstation, mm (x along the bed, y towards the operator, z up).
    #[arg(long, default_value = "0,0,0", value_delimiter = ',', num_args = 3)]
    tracker_origin_mm: Vec<f64>,
    /// The tracker's turn about the vertical in the workstation, degrees.
    #[arg(long, default_value_t = 0.0)]
    tracker_yaw_deg: f64,
    /// Do not store the trial in the work-situation database.
    #[arg(long)]
    no_db: bool,
    #[command(flatten)]
    db: DbArg,
}

/// The bundled default scenario.
pub fn bundled_scenario() -> Result<Scenario> {
    Ok(parse_scenario(DEFAULT_SCENARIO, "scenarios/careful-three-bends.toml (bundled)", Path::new("scenarios"))?)
}

/// The scenario a command line names: a file, or `db:NAME` for a stored work situation; a file
/// naming database entries (its `[database]` table) is resolved through `db` first.
pub fn scenario_from_arg(arg: &Path, db: &DbArg) -> Result<Scenario> {
    Ok(match stored_scenario(db, &arg.to_string_lossy())? {
        Some(text) => parse_scenario(&text, &arg.to_string_lossy(), Path::new("."))?,
        None => {
            let text = std::fs::read_to_string(arg).with_context(|| format!("reading the scenario {}", arg.display()))?;
            // Resolved through the database only when it names entries (a `database` table).
            let names_entries = text.parse::<toml::Table>().is_ok_and(|t| t.contains_key("database"));
            if names_entries {
                let file = arg.display().to_string();
                let resolved = db.open()?.resolve(&text, &file)?;
                parse_scenario(&resolved, &file, arg.parent().unwrap_or(Path::new(".")))?
            } else {
                load_scenario(arg)?
            }
        }
    })
}

pub fn run(args: RunArgs) -> Result<()> {
    // A scenario may name work-situation entries in the database (its `[database]` table), or
    // be one (`db:NAME`): resolved into one self-contained text before it is read.
    let scenario = match &args.scenario {
        Some(arg) => scenario_from_arg(arg, &args.db)?,
        None => bundled_scenario()?,
    };
    // The database opened before the run: a read-only or locked file stops here, not after it.
    let mut db = if args.no_db { None } else { Some(args.db.open()?.writable()?) };
    let started_at = prehensa_press::trial_store::utc_now();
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
    // Who drives the hands: the scenario's operator, recorded or not, or a recorded session.
    let source = match &args.replay {
        Some(path) => {
            let file = std::fs::File::open(path).with_context(|| format!("opening the recording {}", path.display()))?;
            let (name, seed, frames) = read_recording(std::io::BufReader::new(file), &path.display().to_string())?;
            if name != scenario.name || seed != scenario.seed {
                anyhow::bail!("{}: recorded from scenario '{name}' seed {seed}, not '{}' seed {}", path.display(), scenario.name, scenario.seed);
            }
            println!("  replaying {} recorded steps from {}", frames.len(), path.display());
            OperatorSource::Replay(frames)
        }
        None if args.input.is_some() || args.glove.is_some() => {
            let driver = Rc::new(RefCell::new(live_driver(&args, &scenario)?));
            // A live session recorded replays without the devices, bit for bit.
            if args.record.is_some() {
                OperatorSource::DrivenRecorded(driver)
            } else {
                OperatorSource::Driven(driver)
            }
        }
        None if args.record.is_some() => OperatorSource::Recorded,
        None => OperatorSource::Scripted,
    };
    let paced = matches!(source, OperatorSource::Driven(_) | OperatorSource::DrivenRecorded(_));
    let show = |p: &Progress| {
        if !quiet {
            print!(
                "\r  t = {:5.2} / {:.1} s   bends {}/{}   real-time factor {:4.2}   operator: {:<24}",
                p.time, p.duration, p.bends_done, p.bends, p.real_time_factor, p.stage
            );
            let _ = std::io::stdout().flush();
        }
    };
    let (result, frames) = if paced {
        // Live devices: simulated time kept to the wall clock (never ahead of it).
        let mut trial = Trial::with_operator(&scenario, source)?;
        let start = std::time::Instant::now();
        let mut k = 0usize;
        while !trial.finished() {
            if k.is_multiple_of(500) {
                show(&trial.progress());
            }
            let ahead = trial.simulation().time() - start.elapsed().as_secs_f64();
            if ahead > 0.0 {
                std::thread::sleep(std::time::Duration::from_secs_f64(ahead));
            }
            trial.step()?;
            k += 1;
        }
        let frames = trial.take_recording();
        (trial.finish()?, frames)
    } else {
        run_trial_with(&scenario, source, show)?
    };
    if !quiet {
        println!();
    }
    if let Some(path) = &args.record {
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?);
        write_recording(&mut out, &scenario.name, scenario.seed, [RIGHT, LEFT], &frames).with_context(|| format!("writing {}", path.display()))?;
        out.flush().with_context(|| format!("writing {}", path.display()))?;
        println!("  recorded {} operator steps to {}", frames.len(), path.display());
    }
    let mut summary = summary_json(&scenario, &result);
    // Stored whole in one transaction; the id goes into the summary written beside the report.
    if let Some(db) = db.as_mut() {
        db.save_trial(&scenario.text, &result, &mut summary, &started_at)?;
    }
    let (summary_path, report_path) = crate::database_commands::write_report(&args.out, &summary, &result.timeline, &scenario.text)?;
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
        "  sheet dropped: {}{}; smallest fingertip distance to the danger zone {:.1} mm; real-time factor {:.2} (median step {:.0} µs)",
        if result.sheet_dropped { "yes" } else { "no" },
        match result.stacked {
            Some(true) => "; part stacked on the table",
            Some(false) => "; part not stacked",
            None => "",
        },
        result.smallest_fingertip_distance() * 1e3,
        result.real_time_factor(),
        result.step_median * 1e6
    );
    let risk = &result.risk;
    println!(
        "  risk index (HRN): peak R {:.1} ({}) at {:.2} s, mean {:.1}; {} entr{} into the danger zone's {:.0} mm neighbourhood, {:.2} s in it",
        risk.peak_r,
        prehensa_press::risk::hrn_band(risk.peak_r).1,
        risk.peak_at,
        risk.mean_r,
        risk.entries,
        if risk.entries == 1 { "y" } else { "ies" },
        scenario.risk_model.entry_distance * 1e3,
        risk.dwell
    );
    println!("  {}", prehensa_press::trial::verdict(&result));
    if let Some(id) = summary.get("trial_id") {
        println!("  stored as trial {id} in {}", summary["database"].as_str().unwrap_or(""));
    }
    println!("Summary: {}\nReport: {}", summary_path.display(), report_path.display());
    Ok(())
}

/// The live devices of `args` for `scenario`'s hands.
fn live_driver(args: &RunArgs, scenario: &Scenario) -> Result<crate::live::LiveDriver> {
    use prehensa_hand::Side;
    let address = |s: &str| -> Result<prehensa_io::vrpn::client::VrpnAddress> { s.parse().map_err(anyhow::Error::msg) };
    let glove = match (&args.glove, &args.glove_calibration) {
        (Some(g), Some(file)) => {
            let text = std::fs::read_to_string(file).with_context(|| format!("reading the glove calibration {}", file.display()))?;
            let (_, calibration) = prehensa_hand::glove::GloveCalibration::from_toml(&text, &file.display().to_string())?;
            let side = Side::parse(&args.glove_hand).with_context(|| format!("--glove-hand: expected right or left, got {:?}", args.glove_hand))?;
            Some((address(g)?, calibration, side))
        }
        _ => None,
    };
    let config = crate::live::LiveConfig {
        tracker: args.input.as_deref().map(address).transpose()?,
        glove,
        pedal: args.pedal.as_deref().map(address).transpose()?,
        tracker_origin: nalgebra::Vector3::new(args.tracker_origin_mm[0], args.tracker_origin_mm[1], args.tracker_origin_mm[2]) * 1e-3,
        tracker_yaw: args.tracker_yaw_deg.to_radians(),
    };
    let right = scenario.operator.right.build(Side::Right)?;
    let left = scenario.operator.left.build(Side::Left)?;
    Ok(crate::live::LiveDriver::connect(config, [&right, &left]))
}
