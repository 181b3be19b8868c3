//! `prehensa experiment`: virtual experiments with JSON out (`indent`, `sphere-on-plane`,
//! `pad-compression`, `incline`, `pinch`, `power-grasp`, `finger-flexion`).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use prehensa_sim::fem::experiments::{indent, sphere_on_plane, IndenterShape};
use prehensa_sim::fem::indentation::IndentationPoint;
use prehensa_sim::fem::io::load_mesh;
use prehensa_sim::fem::{Formulation, Material, TetMesh};
use prehensa_sim::experiments::incline::Incline;
use prehensa_sim::friction::FrictionCoefficients;
use prehensa_hand::experiments::finger_flexion::finger_flexion;
use prehensa_hand::experiments::pinch::Pinch;
use prehensa_hand::experiments::power_grasp::PowerGrasp;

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
        /// thumb, index, middle, ring or little.
        #[arg(long, default_value = "index")]
        finger: String,
        /// proximal, middle or distal.
        #[arg(long, default_value = "distal")]
        pad: String,
        /// Plate tilt from the palmar normal towards the fingertip, degrees.
        #[arg(long, default_value_t = 0.0)]
        plate_angle: f64,
        /// Depths in metres, comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = vec![0.0, 5e-4, 1e-3, 1.5e-3, 2e-3, 2.5e-3])]
        depths: Vec<f64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        hand: crate::hand_args::HandArgs,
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
        /// Cells across the diameter.
        #[arg(long, default_value_t = 6)]
        resolution: usize,
        /// Tissue density, kg/m³ (for the weight).
        #[arg(long, default_value_t = 1100.0)]
        density: f64,
        #[command(flatten)]
        common: Common,
    },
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

fn print(name: &str, curve: &[IndentationPoint], extra: serde_json::Value, json: bool) -> Result<()> {
    if json {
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
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!("{name}: {extra}");
    println!("{:>10} {:>12} {:>14} {:>6}", "depth mm", "force N", "area mm²", "nodes");
    for p in curve {
        println!("{:>10.4} {:>12.5} {:>14.4} {:>6}", p.depth * 1e3, p.force, p.contact_area * 1e6, p.contact_nodes);
    }
    Ok(())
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
            print("indent", &curve, serde_json::json!({"nodes": mesh.nodes().len(), "tets": mesh.tets().len()}), common.json)
        }
        Which::PadCompression { finger, pad, plate_angle, depths, json, hand } => {
            let hand = hand.build()?;
            let Some(f) = prehensa_hand::Finger::parse(&finger) else { bail!("--finger: expected thumb, index, middle, ring or little, got '{finger}'") };
            let curve = prehensa_hand::pads::pad_compression(&hand, f, &pad, &depths, plate_angle.to_radians())?;
            let material = hand.spec().pads.material.as_str();
            print("pad-compression", &curve, serde_json::json!({"finger": finger, "pad": pad, "plate_angle_deg": plate_angle, "material": material}), json)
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
                println!("  acceleration {:.6} m/s² (closed form {:.6}), displacement {:.6} m, max penetration {:.2e} m", r.acceleration, r.expected_acceleration, r.displacement, r.max_penetration);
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
                println!("  drift {:.3e} m, max penetration {:.3e} m, {:.1} pressing contacts, grip {:.2} N (±{:.1e}), {} unconverged steps, median step {:.0} µs",
                    r.drift, r.max_penetration, r.mean_contacts, r.grip_force, r.force_jitter, r.unconverged_steps, r.median_step_s * 1e6);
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
                println!("{finger} flexion: {} pad–pad contacts pressing with {:.2} N (none straight: {}), pads deformed up to {:.2} mm", r.pad_contacts, r.pad_force, r.contacts_at_rest == 0, r.max_deformation * 1e3);
                println!("  MCP/PIP/DIP {:.1}/{:.1}/{:.1}° for targets {:.1}/{:.1}/{:.1}°", r.angles[0].to_degrees(), r.angles[1].to_degrees(), r.angles[2].to_degrees(), r.targets[0].to_degrees(), r.targets[1].to_degrees(), r.targets[2].to_degrees());
            }
            Ok(())
        }
        Which::SphereOnPlane { radius, resolution, density, common } => {
            let (material, formulation) = common.material()?;
            let r = sphere_on_plane(radius, resolution, &material, formulation, density, &common.depths)?;
            print("sphere-on-plane", &r.curve, serde_json::json!({"nodes": r.nodes, "tets": r.tets, "weight_n": r.weight, "weight_depth_m": r.weight_depth}), common.json)
        }
    }
}
