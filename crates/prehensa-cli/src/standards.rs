//! `prehensa iso13855 …` and `prehensa iso13857 …`: the safety distances of the standards
//! (crates/prehensa-press/src/standards.rs, docs/safety-standards.md), millimetres in and out.

use anyhow::Result;
use clap::{Args, ValueEnum};
use prehensa_press::standards::{iso13855, iso13857, Approach, Device, Opening};

#[derive(Clone, Copy, ValueEnum)]
enum DeviceKind {
    LightCurtain,
    MultiBeam,
    SingleBeam,
    TwoHand,
    LaserAopd,
}

#[derive(Clone, Copy, ValueEnum)]
enum ApproachKind {
    Normal,
    Parallel,
}

#[derive(Args)]
pub struct Iso13855Args {
    /// The protective device.
    #[arg(long, value_enum)]
    device: DeviceKind,
    /// The light curtain's detection capability d, mm.
    #[arg(long, required_if_eq("device", "light-curtain"))]
    resolution_mm: Option<f64>,
    /// T: the device's response time plus the machine's stopping time, s.
    #[arg(long)]
    response_s: f64,
    /// Separate beams (multi-beam): 2, 3 or 4.
    #[arg(long, default_value_t = 4)]
    beams: usize,
    /// Approach across a vertical zone (normal) or along a horizontal one (parallel).
    #[arg(long, value_enum, default_value = "normal")]
    approach: ApproachKind,
    /// The horizontal zone's height above the reference plane (parallel approach), mm.
    #[arg(long)]
    height_mm: Option<f64>,
    /// The ram's closing speed (laser AOPD), mm/s.
    #[arg(long, default_value_t = 200.0)]
    speed_mm_s: f64,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum OpeningKind {
    Slot,
    Square,
    Round,
}

#[derive(Args)]
pub struct Iso13857Args {
    /// The opening's shape.
    #[arg(long, value_enum)]
    opening: OpeningKind,
    /// A slot's width, a square's side or a round hole's diameter, mm.
    #[arg(long)]
    size_mm: f64,
    /// A slot's length, mm (a 20–30 mm slot at most 65 mm long stops the thumb).
    #[arg(long)]
    slot_length_mm: Option<f64>,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run_13855(a: Iso13855Args) -> Result<()> {
    let device = match a.device {
        DeviceKind::LightCurtain => Device::LightCurtain { resolution: a.resolution_mm.unwrap_or(f64::NAN) * 1e-3 },
        DeviceKind::MultiBeam => Device::MultiBeam { beams: a.beams },
        DeviceKind::SingleBeam => Device::SingleBeam,
        DeviceKind::TwoHand => Device::TwoHand,
        DeviceKind::LaserAopd => Device::LaserAopd { closing_speed: a.speed_mm_s * 1e-3 },
    };
    let approach = match a.approach {
        ApproachKind::Normal => Approach::Normal,
        ApproachKind::Parallel => Approach::Parallel,
    };
    let s = iso13855(device, a.response_s, approach, a.height_mm.map(|h| h * 1e-3))?;
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "distance_mm": s.distance * 1e3, "k_mm_s": s.k * 1e3, "c_mm": s.c * 1e3, "t_s": s.time,
                "rule": s.rule, "steps": s.steps,
            })
        );
    } else {
        println!("minimum distance S = {:.1} mm ({})", s.distance * 1e3, s.rule);
        for step in &s.steps {
            println!("  {step}");
        }
    }
    Ok(())
}

pub fn run_13857(a: Iso13857Args) -> Result<()> {
    let opening = match a.opening {
        OpeningKind::Slot => Opening::Slot,
        OpeningKind::Square => Opening::Square,
        OpeningKind::Round => Opening::Round,
    };
    let r = iso13857(opening, a.size_mm * 1e-3, a.slot_length_mm.map(|l| l * 1e-3))?;
    if a.json {
        println!("{}", serde_json::json!({"distance_mm": r.distance * 1e3, "body_part": r.body_part, "row": r.row}));
    } else {
        println!("safety distance ≥ {:.0} mm: the {} reaches through (ISO 13857:2008 Table 4, 14 years and older)", r.distance * 1e3, r.body_part);
        println!("  {}", r.row);
    }
    Ok(())
}
