//! `prehensa press …`: the press brake's geometry and machine files from the command line.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Args, Subcommand};
use prehensa_press::bending::{bending_force, BendGeometry};
use prehensa_press::machine_file::load_machine;

#[derive(Args)]
pub struct PressArgs {
    #[command(subcommand)]
    command: PressCommand,
}

#[derive(Subcommand)]
enum PressCommand {
    /// Air bending in a V-die: the punch-tip depth below the die-shoulder plane for an included
    /// angle (or the angle for a depth), and the bending force with --uts-mpa and --length-mm.
    Bend(BendArgs),
    /// Read and check a machine file; print its main numbers (every problem named if invalid).
    Check {
        /// The machine file (TOML, docs/press-brake.md).
        file: PathBuf,
    },
}

#[derive(Args)]
struct BendArgs {
    /// Die opening V between the shoulders, mm.
    #[arg(long)]
    die_opening_mm: f64,
    /// Sheet thickness, mm.
    #[arg(long)]
    thickness_mm: f64,
    /// Inner bend radius, mm.
    #[arg(long)]
    inner_radius_mm: f64,
    /// Included angle of the bend, degrees (180 = flat).
    #[arg(long, conflicts_with = "depth_mm", required_unless_present = "depth_mm")]
    angle_deg: Option<f64>,
    /// Punch-tip depth below the die-shoulder plane, mm (negative above it).
    #[arg(long)]
    depth_mm: Option<f64>,
    /// Die shoulder radius, mm (0: sharp shoulders).
    #[arg(long, default_value_t = 0.0)]
    shoulder_radius_mm: f64,
    /// The die's included angle, degrees (the punch bottoms out there).
    #[arg(long, default_value_t = 88.0)]
    die_angle_deg: f64,
    /// The punch's included angle, degrees.
    #[arg(long, default_value_t = 88.0)]
    punch_angle_deg: f64,
    /// Ultimate tensile strength of the sheet, MPa (with --length-mm: the bending force).
    #[arg(long, requires = "length_mm")]
    uts_mpa: Option<f64>,
    /// Bend length, mm.
    #[arg(long, requires = "uts_mpa")]
    length_mm: Option<f64>,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

fn bend(a: BendArgs) -> Result<()> {
    let g = BendGeometry {
        die_opening: a.die_opening_mm * 1e-3,
        shoulder_radius: a.shoulder_radius_mm * 1e-3,
        die_angle: a.die_angle_deg.to_radians(),
        punch_angle: a.punch_angle_deg.to_radians(),
        thickness: a.thickness_mm * 1e-3,
        inner_radius: a.inner_radius_mm * 1e-3,
    };
    let (depth, angle) = match (a.angle_deg, a.depth_mm) {
        (Some(angle), None) => (g.depth(angle.to_radians())?, angle.to_radians()),
        (None, Some(depth)) => (depth * 1e-3, g.angle(depth * 1e-3)?),
        _ => bail!("give one of --angle-deg and --depth-mm"),
    };
    let force = match (a.uts_mpa, a.length_mm) {
        (Some(uts), Some(length)) => Some(bending_force(uts * 1e6, length * 1e-3, g.thickness, g.die_opening)?),
        _ => None,
    };
    let (smallest, why) = g.smallest_angle();
    let (_, deepest) = g.depth_range();
    if a.json {
        let mut out = serde_json::json!({
            "depth_mm": depth * 1e3, "angle_deg": angle.to_degrees(),
            "smallest_angle_deg": smallest.to_degrees(), "largest_depth_mm": deepest * 1e3, "limit": why,
        });
        if let Some(f) = force {
            out["force_kN"] = serde_json::json!(f * 1e-3);
        }
        println!("{out}");
    } else {
        println!("included angle {:.3}°  ⇔  punch tip {:.4} mm below the die-shoulder plane", angle.to_degrees(), depth * 1e3);
        println!("reachable: down to {:.3}° at {:.4} mm ({why})", smallest.to_degrees(), deepest * 1e3);
        if let Some(f) = force {
            println!("air-bending force {:.1} kN (F = 1.42 · Rm · L · t² / V)", f * 1e-3);
        }
    }
    Ok(())
}

pub fn run(args: PressArgs) -> Result<()> {
    match args.command {
        PressCommand::Bend(a) => bend(a),
        PressCommand::Check { file } => {
            let m = load_machine(&file)?;
            println!("{}: {}", file.display(), m.name);
            println!("  rated force {:.0} kN, working length {:.0} mm", m.rated_force * 1e-3, m.frame.working_length * 1e3);
            println!(
                "  stroke {:.0} mm, daylight {:.0} mm, punch tip {:.0} mm above the die at top dead centre",
                m.ram.stroke * 1e3,
                m.ram.daylight * 1e3,
                m.open_height() * 1e3
            );
            println!(
                "  approach {:.0} mm/s, closing {:.0} mm/s, bending {:.0} mm/s, return {:.0} mm/s; speed change {:.0} mm above the sheet",
                m.ram.approach.speed * 1e3,
                m.ram.closing.speed * 1e3,
                m.ram.bending.speed * 1e3,
                m.ram.return_motion.speed * 1e3,
                m.ram.speed_change_above_sheet * 1e3
            );
            let v = m.ram.approach.speed;
            println!("  stopping from {:.0} mm/s: {:.2} mm in {:.0} ms", v * 1e3, m.ram.stopping.distance(v) * 1e3, m.ram.stopping.time(v) * 1e3);
            Ok(())
        }
    }
}
