//! `prehensa gains` and `prehensa stability`: the thesis's gain design (Table III.4) and the
//! stability verdicts of a coupling under a time-stepping scheme.

use anyhow::{bail, Result};
use clap::Args;
use prehensa_hand::gains::{analyse, gain_table, Scheme};

/// Arguments of `prehensa gains`.
#[derive(Args, Debug)]
pub struct GainsArgs {
    /// Sampling period Te, seconds (ωe = 2π / Te).
    #[arg(long)]
    period: Option<f64>,
    /// Sampling pulsation ωe, rad/s, instead of --period (the thesis's Table III.4 used 2094.37415).
    #[arg(long, conflicts_with = "period")]
    sampling_pulsation: Option<f64>,
    /// Coupled mass, kg.
    #[arg(long, default_value_t = 1.0)]
    mass: f64,
    /// Damping ratio ξ.
    #[arg(long, default_value_t = 1.0)]
    xi: f64,
}

/// Prints Table III.4 for the given period and mass.
pub fn gains(args: GainsArgs) -> Result<()> {
    let omega_e = match (args.period, args.sampling_pulsation) {
        (Some(t), _) if t > 0.0 => 2.0 * std::f64::consts::PI / t,
        (None, Some(w)) if w > 0.0 => w,
        (None, None) => bail!("give --period T (seconds) or --sampling-pulsation ωe (rad/s)"),
        _ => bail!("--period and --sampling-pulsation must be positive"),
    };
    if !(args.mass > 0.0 && args.xi > 0.0) {
        bail!("--mass and --xi must be positive");
    }
    println!("Gain design (thesis §III.6.2, Table III.4): ωe = {omega_e:.5} rad/s, m = {} kg, ξ = {}", args.mass, args.xi);
    println!("rule: 10 ω0 ≤ ωe ≤ 20 ω0, k = m ω0², b = 2 m ω0 ξ; b ≥ 2√(km) means no overshoot (stability only needs m, b, k > 0)");
    println!("{:>12} {:>12} {:>12} {:>16}", "ω0 (rad/s)", "k (N/m)", "b (N·s/m)", "2√(km) (N·s/m)");
    for row in gain_table(omega_e, args.mass, args.xi) {
        println!("{:>12.2} {:>12.2} {:>12.2} {:>16.2}", row.omega0, row.stiffness, row.damping, row.critical_damping);
    }
    Ok(())
}

/// Arguments of `prehensa stability`.
#[derive(Args, Debug)]
pub struct StabilityArgs {
    /// Mass, kg.
    #[arg(long)]
    mass: f64,
    /// Stiffness, N/m.
    #[arg(long)]
    stiffness: f64,
    /// Damping, N·s/m.
    #[arg(long)]
    damping: f64,
    /// Time step, seconds.
    #[arg(long)]
    period: f64,
    /// explicit (forward Euler), central (thesis Eq. III-94) or implicit (Prehensa's step).
    #[arg(long, default_value = "implicit")]
    scheme: String,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Prints the continuous and discrete verdicts, the poles and the spectral radius.
pub fn stability(args: StabilityArgs) -> Result<()> {
    let Some(scheme) = Scheme::parse(&args.scheme) else {
        bail!("--scheme: expected explicit, central or implicit, got '{}'", args.scheme);
    };
    for (name, v) in [("--mass", args.mass), ("--stiffness", args.stiffness), ("--damping", args.damping), ("--period", args.period)] {
        if !v.is_finite() || v < 0.0 || (name != "--damping" && v == 0.0) {
            bail!("{name}: expected a positive number, got {v}");
        }
    }
    let r = analyse(args.mass, args.stiffness, args.damping, args.period, scheme);
    if args.json {
        let out = serde_json::json!({
            "scheme": args.scheme,
            "continuous_stable": r.continuous_stable,
            "overshoot_free": r.overshoot_free,
            "damping_ratio": r.damping_ratio,
            "characteristic": r.characteristic,
            "discrete_stable": r.discrete_stable,
            "poles": r.poles.iter().map(|p| [p.re, p.im]).collect::<Vec<_>>(),
            "spectral_radius": r.spectral_radius,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!("Coupling m ẍ + b ẋ + k x = 0 with m = {} kg, k = {} N/m, b = {} N·s/m, h = {} s", r.mass, r.stiffness, r.damping, r.period);
    println!("\nContinuous time, m r² + b r + k = 0:");
    println!(
        "  Routh–Hurwitz: {} (a second-order polynomial is stable iff all its coefficients are positive)",
        if r.continuous_stable { "stable" } else { "NOT stable" }
    );
    println!(
        "  damping ratio ξ = b / (2√(km)) = {:.4}: {} (b ≥ 2√(km) is the no-overshoot condition, not a stability condition)",
        r.damping_ratio,
        if r.overshoot_free { "no overshoot" } else { "overshoots" }
    );
    let scheme_text = match scheme {
        Scheme::Explicit => "explicit Euler: x⁺ = x + h v, v⁺ = v + h a(x, v)",
        Scheme::Central => "thesis Eq. III-94: (2m + bh + 2kh²) x⁺ − 4m x + (2m − bh) x⁻ = 0",
        Scheme::Implicit => "Prehensa: v⁺ = v + h a(x + h v⁺, v⁺), x⁺ = x + h v⁺",
    };
    println!("\nDiscrete time, {scheme_text}:");
    println!("  characteristic polynomial z² + ({:.9}) z + ({:.9})", r.characteristic[1], r.characteristic[2]);
    println!("  Jury: {} (P(1) > 0, P(−1) > 0, |a0| < a2)", if r.discrete_stable { "stable" } else { "NOT stable" });
    println!("  poles: {} and {}", r.poles[0], r.poles[1]);
    println!(
        "  spectral radius: {:.9} (error ×{:.6} per step; {})",
        r.spectral_radius,
        r.spectral_radius,
        if r.spectral_radius < 1.0 { "decays" } else { "grows" }
    );
    Ok(())
}
