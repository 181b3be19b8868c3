//! `prehensa experiment`: virtual experiments with JSON out (`indent`, `sphere-on-plane`,
//! `pad-compression`, `incline`, `pinch`, `power-grasp`, `finger-flexion`).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use prehensa_hand::experiments::finger_flexion::finger_flexion;
use prehensa_hand::experiments::pinch::Pinch;
use prehensa_hand::experiments::power_grasp::PowerGrasp;
use prehensa_sim::experiments::incline::Incline;
use prehensa_sim::fem::experiments::{indent, sphere_on_plane, BallMesh, IndenterShape};
use prehensa_sim::fem::indentation::IndentationPoint;
use prehensa_sim::fem::io::load_mesh;
use prehensa_sim::fem::{Formulation, Material, TetMesh};
use prehensa_sim::friction::FrictionCoefficients;

/// Arguments of `prehensa experiment`.
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    #[command(subcommand)]
    which: Which,
}

#[derive(Subcommand, Debug)]
enum Which {
    /// A rigid plate or ball pressed onto the top of a mesh whose base is held.
    Indent {
        /// A .mesh (MEDIT) or .msh (Gmsh 4) file; without it, a box of --box sizes.
        #[arg(long)]
        mesh: Option<PathBuf>,
        /// Box sizes x,y,z in metres (with --spacing) when no --mesh is given.
        #[arg(long, value_delimiter = ',', default_values_t = vec![0.02, 0.02, 0.01])]
        r#box: Vec<f64>,
        /// Box cell size, metres.
        #[arg(long, default_value_t = 0.001)]
        spacing: f64,
        /// plate or sphere.
        #[arg(long, default_value = "plate")]
        indenter: String,
        /// Sphere radius, metres.
        #[arg(long)]
        radius: Option<f64>,
        #[command(flatten)]
        common: Common,
    },
    /// A rigid flat plate pressed onto a pad of a hand.
    PadCompression {
        #[command(flatten)]
        plate: PadPlate,
        /// Depths in metres, comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = vec![0.0, 5e-4, 1e-3, 1.5e-3, 2e-3, 2.5e-3])]
        depths: Vec<f64>,
        /// Pad meshing resolutions to compare (mesh convergence), comma-separated; default: the
        /// model file's.
        #[arg(long, value_delimiter = ',')]
        resolutions: Vec<usize>,
    },
    /// Fits a pad's Young's modulus to a measured force–depth curve of a flat plate pressed on
    /// it; prints the modulus to put in the model file (`[pads] young_kpa`) and the misfit.
    CalibratePad {
        /// CSV of `depth_mm,force_N` lines (`#` comments and a header line allowed).
        #[arg(long)]
        data: PathBuf,
        #[command(flatten)]
        plate: PadPlate,
    },
    /// A block released on a tilted plane: sticks below the friction angle, slides above.
    Incline {
        /// Slope, degrees.
        #[arg(long, default_value_t = 30.0)]
        angle: f64,
        /// Static friction coefficient.
        #[arg(long, default_value_t = 0.5)]
        mu: f64,
        /// Dynamic friction coefficient (default: equal to --mu).
        #[arg(long)]
        mu_dynamic: Option<f64>,
        /// Block mass, kg.
        #[arg(long, default_value_t = 1.0)]
        mass: f64,
        /// Simulated time, s.
        #[arg(long, default_value_t = 1.0)]
        duration: f64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Two index-finger pulps squeezing an upright cylinder with a set grip force.
    Pinch {
        /// Friction coefficient pulp–cylinder.
        #[arg(long, default_value_t = 0.5)]
        mu: f64,
        /// Grip force of each finger, N.
        #[arg(long, default_value_t = 1.226)]
        grip_force: f64,
        /// Cylinder mass, kg.
        #[arg(long, default_value_t = 0.1)]
        mass: f64,
        /// Simulated time after release, s.
        #[arg(long, default_value_t = 2.0)]
        duration: f64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        hand: crate::hand_args::HandArgs,
    },
    /// The padded hand closing on a cylinder, lifting it, holding it, then opening.
    PowerGrasp {
        /// Cylinder mass, kg.
        #[arg(long, default_value_t = 0.3)]
        mass: f64,
        /// Friction skin–cylinder (static; default: the bundled skin–steel 0.6 / 0.5).
        #[arg(long)]
        mu: Option<f64>,
        /// Holding time, s.
        #[arg(long, default_value_t = 10.0)]
        duration: f64,
        /// Bone capsules only, no pads.
        #[arg(long)]
        rigid: bool,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        hand: crate::hand_args::HandArgs,
    },
    /// One finger closing until its own pads press on each other (Fig. IV.104).
    FingerFlexion {
        /// index, middle, ring or little.
        #[arg(long, default_value = "index")]
        finger: String,
        /// Closing time, s.
        #[arg(long, default_value_t = 1.0)]
        duration: f64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        hand: crate::hand_args::HandArgs,
    },
    /// The thesis's elastic sphere pressed onto a rigid plane (Fig. IV.109).
    SphereOnPlane {
        /// Sphere radius, metres.
        #[arg(long, default_value_t = 0.01)]
        radius: f64,
        /// Cells across the diameter (the structured ball).
        #[arg(long, default_value_t = 6)]
        resolution: usize,
        /// An unstructured (Delaunay) ball of this many nodes instead; 180 gives the thesis's 180
        /// nodes and 200 skin triangles.
        #[arg(long)]
        nodes: Option<usize>,
        /// Seed of the unstructured ball's interior nodes.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Tissue density, kg/m³ (for the weight).
        #[arg(long, default_value_t = 1100.0)]
        density: f64,
        #[command(flatten)]
        common: Common,
    },
}

/// A flat plate on one pad of a hand: which pad, the plate's tilt, the output.
#[derive(Args, Debug)]
struct PadPlate {
    /// thumb, index, middle, ring or little.
    #[arg(long, default_value = "index")]
    finger: String,
    /// proximal, middle or distal.
    #[arg(long, default_value = "distal")]
    pad: String,
    /// Plate tilt from the palmar normal towards the fingertip, degrees.
    #[arg(long, default_value_t = 0.0)]
    plate_angle: f64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Also draw the curves as an SVG file.
    #[arg(long)]
    plot: Option<PathBuf>,
    #[command(flatten)]
    hand: crate::hand_args::HandArgs,
}

impl PadPlate {
    fn finger(&self) -> Result<prehensa_hand::Finger> {
        prehensa_hand::Finger::parse(&self.finger).with_context(|| format!("--finger: expected thumb, index, middle, ring or little, got '{}'", self.finger))
    }
}

#[derive(Args, Debug)]
struct Common {
    /// Young's modulus, Pa (thesis rubber: 1e7).
    #[arg(long, default_value_t = 1e7)]
    young: f64,
    /// Poisson's ratio (thesis: 0.49).
    #[arg(long, default_value_t = 0.49)]
    poisson: f64,
    /// p1 (plain, the thesis's) or anp (average nodal pressure, locking-free).
    #[arg(long, default_value = "anp")]
    formulation: String,
    /// Depths in metres, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = vec![0.0, 1e-4, 2e-4, 3e-4, 4e-4, 5e-4])]
    depths: Vec<f64>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Also draw the curves as an SVG file.
    #[arg(long)]
    plot: Option<PathBuf>,
}

impl Common {
    fn material(&self) -> Result<(Material, Formulation)> {
        let m = Material::new(self.young, self.poisson).context("--young/--poisson")?;
        let f = match self.formulation.as_str() {
            "p1" => Formulation::P1,
            "anp" => Formulation::AverageNodalPressure,
            other => bail!("--formulation: expected p1 or anp, got '{other}'"),
        };
        Ok((m, f))
    }
}

/// Force against depth and contact area against force, one series per curve, as SVG.
fn plot(path: &std::path::Path, title: &str, curves: &[(String, &[IndentationPoint])]) -> Result<()> {
    use crate::plot::{svg, Panel, Series};
    let series =
        |f: &dyn Fn(&IndentationPoint) -> (f64, f64)| curves.iter().map(|(name, c)| Series { name: name.clone(), points: c.iter().map(f).collect() }).collect();
    let panels = [
        Panel { title: "force against depth".into(), x_label: "depth (mm)".into(), y_label: "force (N)".into(), series: series(&|p| (p.depth * 1e3, p.force)) },
        Panel {
            title: "contact area against force".into(),
            x_label: "force (N)".into(),
            y_label: "contact area (mm²)".into(),
            series: series(&|p| (p.force, p.contact_area * 1e6)),
        },
    ];
    std::fs::write(path, svg(title, &panels)).with_context(|| format!("--plot: cannot write {}", path.display()))?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// A curve as the JSON the experiments print: depth, force, contact area, nodes, plus `extra`.
fn curve_json(name: &str, curve: &[IndentationPoint], extra: serde_json::Value) -> serde_json::Value {
    let mut out = serde_json::json!({
        "experiment": name,
        "depth": curve.iter().map(|p| p.depth).collect::<Vec<_>>(),
        "force": curve.iter().map(|p| p.force).collect::<Vec<_>>(),
        "contact_area": curve.iter().map(|p| p.contact_area).collect::<Vec<_>>(),
        "contact_nodes": curve.iter().map(|p| p.contact_nodes).collect::<Vec<_>>(),
    });
    if let (Some(o), Some(e)) = (out.as_object_mut(), extra.as_object()) {
        o.extend(e.clone());
    }
    out
}

fn print_table(name: &str, curve: &[IndentationPoint], extra: &serde_json::Value) {
    println!("{name}: {extra}");
    println!("{:>10} {:>12} {:>14} {:>6}", "depth mm", "force N", "area mm²", "nodes");
    for p in curve {
        println!("{:>10.4} {:>12.5} {:>14.4} {:>6}", p.depth * 1e3, p.force, p.contact_area * 1e6, p.contact_nodes);
    }
}

fn print(name: &str, curve: &[IndentationPoint], extra: serde_json::Value, json: bool) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(&curve_json(name, curve, extra))?);
    } else {
        print_table(name, curve, &extra);
    }
    Ok(())
}

/// Reads `depth_mm,force_N` lines; every bad line is named.
fn read_force_depth(path: &std::path::Path) -> Result<(Vec<f64>, Vec<f64>)> {
    let text = std::fs::read_to_string(path).with_context(|| format!("--data: cannot read {}", path.display()))?;
    let (mut depths, mut forces) = (Vec::new(), Vec::new());
    let mut problems = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split([',', ';', '\t', ' ']).filter(|c| !c.is_empty()).collect();
        match (cells.len(), cells.first().and_then(|c| c.parse::<f64>().ok()), cells.get(1).and_then(|c| c.parse::<f64>().ok())) {
            (2, Some(d), Some(f)) if d.is_finite() && f.is_finite() && d >= 0.0 && f >= 0.0 => {
                depths.push(d * 1e-3);
                forces.push(f);
            }
            // A header line (words, not numbers) is allowed first.
            (_, None, _) if depths.is_empty() && problems.is_empty() && n == 0 => {}
            _ => problems.push(format!("line {}: expected 'depth_mm,force_N' with two non-negative numbers, got '{line}'", n + 1)),
        }
    }
    if !problems.is_empty() {
        bail!("{}: {}", path.display(), problems.join("; "));
    }
    if depths.is_empty() {
        bail!("{}: no data lines (expected 'depth_mm,force_N')", path.display());
    }
    Ok((depths, forces))
}

/// Runs the experiment.
pub fn run(args: ExperimentArgs) -> Result<()> {
    match args.which {
        Which::Indent { mesh, r#box, spacing, indenter, radius, common } => {
            let (material, formulation) = common.material()?;
            let mesh = match mesh {
                Some(path) => load_mesh(&path)?,
                None => {
                    let [x, y, z] = r#box[..] else { bail!("--box: expected three sizes x,y,z in m") };
                    TetMesh::box_mesh(nalgebra::Vector3::new(x, y, z), spacing)?
                }
            };
            let shape = match (indenter.as_str(), radius) {
                ("plate", None) => IndenterShape::Plate,
                ("sphere", Some(r)) => IndenterShape::Sphere(r),
                _ => bail!("--indenter: plate (no --radius) or sphere with --radius in m"),
            };
            let curve = indent(&mesh, &material, formulation, shape, &common.depths)?;
            if let Some(path) = &common.plot {
                plot(
                    path,
                    &format!("indentation by a {indenter} ({} tets, E = {} kPa, ν = {})", mesh.tets().len(), common.young * 1e-3, common.poisson),
                    &[(indenter.clone(), &curve)],
                )?;
            }
            print("indent", &curve, serde_json::json!({"nodes": mesh.nodes().len(), "tets": mesh.tets().len()}), common.json)
        }
        Which::PadCompression { plate, depths, resolutions } => {
            let hand = plate.hand.build()?;
            let f = plate.finger()?;
            let PadPlate { finger, pad, plate_angle, json, .. } = &plate;
            let material = hand.spec().pads.material.as_str();
            // One curve per meshing resolution asked (ellipsoid cells across; shells get half).
            let meshings: Vec<(usize, usize)> = if resolutions.is_empty() {
                vec![(hand.spec().pads.resolution, hand.spec().pads.shell_resolution)]
            } else {
                resolutions.iter().map(|&r| (r, (r / 2).max(1))).collect()
            };
            let mut curves = Vec::new();
            for (resolution, shell) in meshings {
                let mut spec = hand.spec().clone();
                spec.pads.resolution = resolution;
                spec.pads.shell_resolution = shell;
                let meshed = prehensa_hand::pads::find_pad(&prehensa_hand::Hand::from_spec(spec, hand.side()), f, pad)?;
                let curve = prehensa_hand::pads::plate_compression(&meshed, &depths, plate_angle.to_radians())?;
                curves.push((resolution, meshed.mesh.tets().len(), curve));
            }
            if let Some(path) = &plate.plot {
                let named: Vec<(String, &[IndentationPoint])> = curves.iter().map(|(r, t, c)| (format!("resolution {r} ({t} tets)"), c.as_slice())).collect();
                plot(path, &format!("{finger} {pad} pad under a flat plate ({material}, plate at {plate_angle}°)"), &named)?;
            }
            let extra = |resolution: &usize, tets: &usize| serde_json::json!({"finger": finger, "pad": pad, "plate_angle_deg": plate_angle, "material": material, "resolution": resolution, "tets": tets});
            if *json {
                // One object for one meshing (as the other experiments), a list for several.
                let mut all: Vec<serde_json::Value> = curves.iter().map(|(r, t, c)| curve_json("pad-compression", c, extra(r, t))).collect();
                let out = if all.len() == 1 { all.remove(0) } else { serde_json::Value::Array(all) };
                println!("{}", serde_json::to_string_pretty(&out)?);
            } else {
                for (r, t, c) in &curves {
                    print_table("pad-compression", c, &extra(r, t));
                }
            }
            Ok(())
        }
        Which::CalibratePad { data, plate } => {
            let hand = plate.hand.build()?;
            let f = plate.finger()?;
            let PadPlate { finger, pad, plate_angle, json, .. } = &plate;
            let (depths, forces) = read_force_depth(&data)?;
            let fit = prehensa_hand::pads::calibrate_pad(&hand, f, pad, &depths, &forces, plate_angle.to_radians())?;
            if let Some(path) = &plate.plot {
                use crate::plot::{svg, Panel, Series};
                let measured =
                    Series { name: format!("measured ({})", data.display()), points: depths.iter().zip(&forces).map(|(d, f)| (d * 1e3, *f)).collect() };
                let model = Series {
                    name: format!("linear model, E = {:.1} kPa", fit.young * 1e-3),
                    points: depths.iter().zip(&fit.predicted).map(|(d, f)| (d * 1e3, *f)).collect(),
                };
                let panel =
                    Panel { title: "force against depth".into(), x_label: "depth (mm)".into(), y_label: "force (N)".into(), series: vec![measured, model] };
                std::fs::write(path, svg(&format!("{finger} {pad} pad: calibration"), &[panel]))
                    .with_context(|| format!("--plot: cannot write {}", path.display()))?;
                eprintln!("wrote {}", path.display());
            }
            if *json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&serde_json::json!({
                        "experiment": "calibrate-pad", "finger": finger, "pad": pad, "young_pa": fit.young, "depth": depths, "force": forces,
                        "predicted_force": fit.predicted, "rms_log_error": fit.rms_log_error, "max_relative_error": fit.max_relative_error,
                    }))?
                );
            } else {
                println!(
                    "{finger} {pad} pad fitted to {}: E = {:.2} kPa (put young_kpa = {:.2} under [pads]); rms log error {:.3}, worst point off by {:.0} %",
                    data.display(),
                    fit.young * 1e-3,
                    fit.young * 1e-3,
                    fit.rms_log_error,
                    fit.max_relative_error * 100.0
                );
                println!("{:>10} {:>12} {:>12}", "depth mm", "measured N", "model N");
                for ((d, m), p) in depths.iter().zip(&forces).zip(&fit.predicted) {
                    println!("{:>10.3} {:>12.4} {:>12.4}", d * 1e3, m, p);
                }
            }
            Ok(())
        }
        Which::Incline { angle, mu, mu_dynamic, mass, duration, json } => {
            let friction = FrictionCoefficients { static_mu: mu, dynamic_mu: mu_dynamic.unwrap_or(mu) };
            let r = Incline { angle: angle.to_radians(), friction, mass, duration, timestep: 1e-3 }.run()?;
            let out = serde_json::json!({
                "experiment": "incline", "angle_deg": angle, "mu": mu, "mu_dynamic": friction.dynamic_mu, "mass_kg": mass,
                "sliding": r.sliding, "acceleration": r.acceleration, "expected_acceleration": r.expected_acceleration,
                "displacement": r.displacement, "max_penetration": r.max_penetration, "converged": r.converged,
                "friction_angle_deg": mu.atan().to_degrees(),
            });
            if json {
                println!("{}", serde_json::to_string_pretty(&out)?);
            } else {
                println!("incline {angle}° (friction angle {:.2}°): {}", mu.atan().to_degrees(), if r.sliding { "slides" } else { "sticks" });
                println!(
                    "  acceleration {:.6} m/s² (closed form {:.6}), displacement {:.6} m, max penetration {:.2e} m",
                    r.acceleration, r.expected_acceleration, r.displacement, r.max_penetration
                );
            }
            Ok(())
        }
        Which::Pinch { mu, grip_force, mass, duration, json, hand } => {
            let hand = hand.build()?;
            let r = Pinch { mu, grip_force, mass, duration, ..Default::default() }.run(&hand)?;
            let out = serde_json::json!({
                "experiment": "pinch", "mu": mu, "grip_force_n": grip_force, "mass_kg": mass,
                "held": r.held, "slip": r.slip, "final_speed": r.final_speed, "threshold_mu": r.threshold_mu,
                "mean_contacts": r.mean_contacts, "unconverged_steps": r.unconverged_steps,
            });
            if json {
                println!("{}", serde_json::to_string_pretty(&out)?);
            } else {
                println!("pinch μ = {mu} (threshold m g / 2F = {:.4}): {}", r.threshold_mu, if r.held { "held" } else { "slipped" });
                println!("  slip {:.4} m, final speed {:.2e} m/s, {:.1} contacts on average", r.slip, r.final_speed, r.mean_contacts);
            }
            Ok(())
        }
        Which::PowerGrasp { mass, mu, duration, rigid, json, hand } => {
            let hand = hand.build()?;
            let r = PowerGrasp { mass, mu: mu.map(|m| (m, m)), duration, pads: !rigid, ..Default::default() }.run(&hand)?;
            let out = serde_json::json!({
                "experiment": "power-grasp", "mass_kg": mass, "duration_s": duration, "pads": !rigid,
                "held": r.held, "drift": r.drift, "max_penetration": r.max_penetration, "mean_contacts": r.mean_contacts,
                "dropped": r.dropped, "drop": r.drop, "unconverged_steps": r.unconverged_steps,
                "median_step_s": r.median_step_s, "grip_force_n": r.grip_force, "force_jitter_n": r.force_jitter,
            });
            if json {
                println!("{}", serde_json::to_string_pretty(&out)?);
            } else {
                println!("power grasp of a {mass} kg cylinder, {duration} s hold: {}", if r.held { "held" } else { "not held" });
                println!(
                    "  drift {:.3e} m, max penetration {:.3e} m, {:.1} pressing contacts, grip {:.2} N (±{:.1e}), {} unconverged steps, median step {:.0} µs",
                    r.drift,
                    r.max_penetration,
                    r.mean_contacts,
                    r.grip_force,
                    r.force_jitter,
                    r.unconverged_steps,
                    r.median_step_s * 1e6
                );
                println!("  on opening: {}", if r.dropped { "released" } else { "still held" });
            }
            Ok(())
        }
        Which::FingerFlexion { finger, duration, json, hand } => {
            let hand = hand.build()?;
            let Some(f) = prehensa_hand::Finger::parse(&finger) else { bail!("--finger: expected index, middle, ring or little, got '{finger}'") };
            let r = finger_flexion(&hand, f, duration)?;
            let out = serde_json::json!({
                "experiment": "finger-flexion", "finger": finger, "pad_contacts": r.pad_contacts, "pad_force_n": r.pad_force,
                "contacts_at_rest": r.contacts_at_rest, "angles_rad": r.angles, "targets_rad": r.targets,
                "max_deformation": r.max_deformation, "unconverged_steps": r.unconverged_steps, "fallbacks": r.fallbacks,
            });
            if json {
                println!("{}", serde_json::to_string_pretty(&out)?);
            } else {
                println!(
                    "{finger} flexion: {} pad–pad contacts pressing with {:.2} N (none straight: {}), pads deformed up to {:.2} mm",
                    r.pad_contacts,
                    r.pad_force,
                    r.contacts_at_rest == 0,
                    r.max_deformation * 1e3
                );
                println!(
                    "  MCP/PIP/DIP {:.1}/{:.1}/{:.1}° for targets {:.1}/{:.1}/{:.1}°",
                    r.angles[0].to_degrees(),
                    r.angles[1].to_degrees(),
                    r.angles[2].to_degrees(),
                    r.targets[0].to_degrees(),
                    r.targets[1].to_degrees(),
                    r.targets[2].to_degrees()
                );
            }
            Ok(())
        }
        Which::SphereOnPlane { radius, resolution, nodes, seed, density, common } => {
            let (material, formulation) = common.material()?;
            let ball = match nodes {
                Some(nodes) => BallMesh::Unstructured { nodes, seed },
                None => BallMesh::Structured(resolution),
            };
            let r = sphere_on_plane(radius, ball, &material, formulation, density, &common.depths)?;
            if let Some(path) = &common.plot {
                plot(
                    path,
                    &format!("elastic sphere on a rigid plane ({} nodes, {} tets, E = {} kPa, ν = {})", r.nodes, r.tets, common.young * 1e-3, common.poisson),
                    &[(format!("{} nodes, {} tets", r.nodes, r.tets), &r.curve)],
                )?;
            }
            print(
                "sphere-on-plane",
                &r.curve,
                serde_json::json!({"nodes": r.nodes, "tets": r.tets, "weight_n": r.weight, "weight_depth_m": r.weight_depth}),
                common.json,
            )
        }
    }
}
