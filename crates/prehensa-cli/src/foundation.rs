//! `prehensa foundation`: the hand pipeline end to end (the main job before the press brake) —
//! model → anthropometric family → a 5-sensor-glove closing motion completed by the
//! couplings → fingertip IK tracking that motion → the dynamic hand tracked through its virtual
//! couplings → pinch and power grasp with the padded hand → URDF/MJCF exports — and writes its
//! report.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use prehensa_hand::anatomy::{dof_index, Finger};
use prehensa_hand::experiments::pinch::Pinch;
use prehensa_hand::experiments::power_grasp::PowerGrasp;
use prehensa_hand::gains::{analyse, design_gains, Scheme};
use prehensa_hand::tracking::track_fast_motion;
use prehensa_hand::{Hand, Sex, Side};
use prehensa_sim::export::{to_mjcf, to_urdf};
use prehensa_sim::stats::median;

use crate::hand_args::HandArgs;

/// Arguments of `prehensa foundation`.
#[derive(Args, Debug)]
pub struct FoundationArgs {
    #[command(flatten)]
    hand: HandArgs,
    /// Folder for the report and exported models.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Samples of the scripted glove motion (1 s of motion).
    #[arg(long, default_value_t = 1000)]
    samples: usize,
}

/// Runs the job and prints the report.
pub fn run(args: FoundationArgs) -> Result<()> {
    let hand = args.hand.build()?;
    let mut report = String::new();
    let spec = hand.spec();
    let _ = writeln!(report, "Prehensa foundation report (the hand and grasping pipeline; the press-brake trials are `prehensa run`)");
    let _ = writeln!(
        report,
        "\nModel: '{}', {} hand, {} finger joints on the palm, {} links",
        spec.name,
        hand.side(),
        hand.joint_names().len(),
        hand.link_names().len()
    );
    let _ = writeln!(
        report,
        "  hand length {:.1} mm, palm {:.1} × {:.1} × {:.1} mm, mass {:.3} kg",
        spec.hand_length() * 1e3,
        spec.palm.length * 1e3,
        spec.palm.width * 1e3,
        spec.palm.thickness * 1e3,
        hand.multibody().total_mass()
    );

    let _ = writeln!(report, "\nAnthropometric family (Table TA1.10 FAA hand lengths, Buchholz 1992 ratios):");
    let _ = writeln!(report, "  {:<8} {:>4} {:>10} {:>10} {:>12} {:>9}", "sex", "pct", "length mm", "palm w mm", "index PP mm", "mass kg");
    for sex in [Sex::Female, Sex::Male] {
        for p in [5.0, 50.0, 95.0] {
            let h = Hand::from_anthropometry(Side::Right, None, Some((sex, p)))?;
            let s = h.spec();
            let _ = writeln!(
                report,
                "  {:<8} {:>4} {:>10.1} {:>10.1} {:>12.1} {:>9.3}",
                format!("{sex:?}").to_lowercase(),
                p,
                s.hand_length() * 1e3,
                s.palm.width * 1e3,
                s.finger(Finger::Index).segments[0].length * 1e3,
                h.multibody().total_mass()
            );
        }
    }

    // A 5-sensor glove closes the hand over 1 s; the couplings fill the other 15 joints.
    let n = args.samples.max(2);
    let limits = hand.joint_limits();
    let mut measured = vec![false; 20];
    for f in Finger::ALL {
        measured[dof_index(f, 1)] = true;
    }
    let mut postures = Vec::with_capacity(n);
    for k in 0..n {
        let s = k as f64 / (n - 1) as f64;
        let closing = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
        let mut q = vec![f64::NAN; 20];
        for f in Finger::ALL {
            let (lo, hi) = limits[dof_index(f, 1)];
            let top = if f == Finger::Thumb { 60f64.to_radians() } else { 0.8 * hi };
            q[dof_index(f, 1)] = lo.max(0.0) + closing * (top - lo.max(0.0));
        }
        postures.push(hand.apply_couplings(&q, &measured)?);
    }
    // Fingertip IK tracks the motion, warm-started from the previous sample (as a marker-driven
    // hand would run).
    let mut q = postures[0].clone();
    let mut worst: f64 = 0.0;
    let mut ik_times = Vec::with_capacity(n);
    let mut fk_times = Vec::with_capacity(n);
    for posture in &postures {
        let t0 = Instant::now();
        let targets = hand.fingertip_positions(posture)?;
        fk_times.push(t0.elapsed().as_secs_f64());
        let t1 = Instant::now();
        let r = hand.inverse_kinematics(&targets, &q, false, 1e-9)?;
        ik_times.push(t1.elapsed().as_secs_f64());
        q = r.q;
        worst = worst.max(r.errors.iter().cloned().fold(0.0, f64::max));
    }
    let tips = hand.fingertip_positions(postures.last().expect("n ≥ 2"))?;
    let _ = writeln!(report, "\nGlove closing motion: {n} samples, 5 measured joints, 15 from the couplings (Eq. I-2…I-7)");
    let _ = writeln!(report, "  final fingertips (palm frame, mm):");
    for f in Finger::ALL {
        let t = tips[f.index()] * 1e3;
        let _ = writeln!(report, "    {:<7} {:>7.1} {:>7.1} {:>7.1}", f.name(), t[0], t[1], t[2]);
    }
    let _ = writeln!(report, "  fingertip IK tracking: worst error {worst:.2e} m over {n} samples");
    let _ = writeln!(report, "  median time: forward kinematics {:.2} µs, IK (5 fingers) {:.2} µs", median(&mut fk_times) * 1e6, median(&mut ik_times) * 1e6);

    // The dynamic hand: tracked through the implicit couplings on a fast recorded-style motion.
    let _ = writeln!(report, "\nTracked hand (6D palm spring + joint PD, Table III.4 gains, 1 ms step, 1.5 s of 2 m/s / 720°/s motion):");
    for (k, b, label) in [(1.0, 1.0, "Table III.4 gains"), (100.0, 10.0, "stiffness ×100, ξ = 1")] {
        let s = track_fast_motion(&hand, 1e-3, k, b, 1.5)?;
        let _ = writeln!(
            report,
            "  {label:<22} palm lag rms {:.1} mm / max {:.1} mm, rotation rms {:.2}° / max {:.2}°, joints rms {:.2}°, rollbacks {}, median step {:.1} µs",
            s.rms_position * 1e3,
            s.max_position * 1e3,
            s.rms_orientation.to_degrees(),
            s.max_orientation.to_degrees(),
            s.rms_joint.to_degrees(),
            s.fallbacks,
            s.median_step_s * 1e6
        );
    }
    let (k, b) = design_gains(1e-3, hand.multibody().total_mass(), 1.0);
    let st = analyse(hand.multibody().total_mass(), k, b, 1e-3, Scheme::Implicit);
    let ex = analyse(hand.multibody().total_mass(), k * 100.0, b * 10.0, 1e-3, Scheme::Explicit);
    let _ = writeln!(
        report,
        "  palm coupling k = {k:.0} N/m, b = {b:.1} N·s/m: spectral radius {:.6} (implicit step); stiffness ×100 under explicit Euler would give {:.3}",
        st.spectral_radius, ex.spectral_radius
    );

    // Grasping: the frictional contact pipeline end to end on the padded hand.
    let _ = writeln!(report, "\nGrasping (padded hand, frictional contact with exact Coulomb cones, 1 ms step):");
    let mass = 0.1;
    let threshold = 0.4;
    let grip = mass * 9.81 / (2.0 * threshold);
    for mu in [0.36, 0.44] {
        let r = Pinch { mu, grip_force: grip, mass, duration: 1.0, ..Default::default() }.run(&hand)?;
        let outcome = if r.held { format!("held (sank {:.1} mm into the pulps)", r.slip * 1e3) } else { format!("slipped out (fell {:.2} m in 1 s)", r.slip) };
        let _ = writeln!(report, "  pinch of a {mass} kg cylinder at {grip:.3} N per finger, μ = {mu} (threshold m g / 2F = {threshold}): {outcome}");
    }
    let g = PowerGrasp { duration: 2.0, ..Default::default() }.run(&hand)?;
    let _ = writeln!(
        report,
        "  power grasp of a 0.3 kg cylinder, 2 s hold: {}, drift {:.1e} m, penetration {:.1e} m, {:.0} pressing contacts, median step {:.0} µs; {} on opening",
        if g.held { "held" } else { "not held" },
        g.drift,
        g.max_penetration,
        g.mean_contacts,
        g.median_step_s * 1e6,
        if g.dropped { "released" } else { "still held" }
    );

    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let urdf = args.out.join(format!("hand-{}.urdf", hand.side()));
    let mjcf = args.out.join(format!("hand-{}.xml", hand.side()));
    std::fs::write(&urdf, to_urdf(hand.multibody())).with_context(|| format!("writing {}", urdf.display()))?;
    std::fs::write(&mjcf, to_mjcf(hand.multibody())).with_context(|| format!("writing {}", mjcf.display()))?;
    let _ = writeln!(report, "\nExports: {} and {}", urdf.display(), mjcf.display());
    let path = args.out.join("report.txt");
    std::fs::write(&path, &report).with_context(|| format!("writing {}", path.display()))?;
    print!("{report}");
    println!("Report written to {}", path.display());
    Ok(())
}
