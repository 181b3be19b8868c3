//! The hand's soft pads as finite-element meshes in their bone's frame (so bone motion never
//! strains them): a fingertip pulp on every distal phalanx, a phalangeal pad on every other
//! phalanx, and the thenar, hypothenar and metacarpo-phalangeal palm pads (thesis §I.5, §IV.4).

use nalgebra::Vector3;
use prehensa_sim::fem::indentation::{indentation_curve, IndentationPoint, Indenter};
use prehensa_sim::fem::{FemError, Formulation, Material, TetMesh};
use prehensa_sim::se3::rotation_about_axis;

use crate::anatomy::{Finger, Side};
use crate::hand::Hand;
use crate::spec::{FingerPadSpec, PadMaterial};

/// Young's modulus of the human default, Pa: the low end of the 0.07–0.2 MPa effective moduli
/// reported from Hertz fits to in-vivo finger contact, which keeps the default pulp under the
/// thesis's 5 N at 2.5 mm (see `docs/pads.md`; not yet fitted to a force–displacement curve).
pub const HUMAN_YOUNG: f64 = 7.0e4;
/// Poisson's ratio of soft tissue (nearly incompressible).
pub const TISSUE_POISSON: f64 = 0.49;
/// The thesis's rubber, Pa.
pub const RUBBER_YOUNG: f64 = 1.0e7;

/// Damping time of the pads in contact, s: `K (δ + α δ̇) = f` (Kelvin–Voigt). In-vivo fingertip
/// pulp relaxes with time constants from a few to ~100 ms (Pawluk & Howe 1999, J. Biomech. Eng.
/// 121:178–183); 10 ms damps the bounce and rocking of a quasi-static pad without making it creep
/// visibly over a grasp.
pub const PAD_DAMPING_TIME: f64 = 0.01;

impl PadMaterial {
    /// Surface material of the pad in the friction table.
    pub fn surface(self) -> &'static str {
        match self {
            PadMaterial::Human => "skin",
            PadMaterial::Rubber => "rubber",
        }
    }

    /// The linear-elastic material and the element used with it.
    pub fn material(self) -> (Material, Formulation) {
        match self {
            PadMaterial::Human => (Material { young: HUMAN_YOUNG, poisson: TISSUE_POISSON }, Formulation::AverageNodalPressure),
            PadMaterial::Rubber => (Material { young: RUBBER_YOUNG, poisson: TISSUE_POISSON }, Formulation::P1),
        }
    }
}

/// One pad.
#[derive(Clone, Debug)]
pub struct Pad {
    /// Name, e.g. `index_distal_pad`, `thenar_pad`.
    pub name: String,
    /// The link (body) it is fixed to.
    pub link: String,
    /// Mesh in the link frame, metres.
    pub mesh: TetMesh,
    /// Nodes fixed to the bone.
    pub fixed: Vec<usize>,
    /// Material.
    pub material: Material,
    /// Element.
    pub formulation: Formulation,
}

/// Distance from `p` to the segment from the origin to `(length, 0, 0)`.
fn distance_to_axis(p: &Vector3<f64>, length: f64) -> f64 {
    let t = p[0].clamp(0.0, length);
    (p - Vector3::new(t, 0.0, 0.0)).norm()
}

fn mirror_if_left(mesh: TetMesh, side: Side, described: Side) -> Result<TetMesh, FemError> {
    if side == described {
        return Ok(mesh);
    }
    let nodes = mesh.nodes().iter().map(|p| Vector3::new(p[0], -p[1], p[2])).collect();
    Ok(TetMesh::new(nodes, mesh.tets().to_vec())?)
}

fn finger_pad(pad: &FingerPadSpec, resolution: usize, shell_resolution: usize) -> Result<TetMesh, FemError> {
    let mesh = match *pad {
        FingerPadSpec::Pulp { centre, semi_axes } => TetMesh::ellipsoid(semi_axes, resolution)?.mapped(|p| p + centre)?,
        FingerPadSpec::Shell { start, length, inner_radius, outer_radius, arc } => {
            TetMesh::cylindrical_shell(inner_radius, outer_radius, length, arc, shell_resolution)?.mapped(|p| p + Vector3::new(start, 0.0, 0.0))?
        }
    };
    Ok(mesh)
}

impl Hand {
    /// The pads of this hand, meshes in their links' frames.
    pub fn pads(&self) -> Result<Vec<Pad>, FemError> {
        let spec = self.spec();
        let pads = &spec.pads;
        let (mut material, formulation) = pads.material.material();
        if let Some(young) = pads.young {
            material.young = young;
        }
        let attach = pads.attach_distance;
        let mut out = Vec::new();
        for finger in Finger::ALL {
            let f = spec.finger(finger);
            for (s, seg_name) in finger.segment_names().iter().enumerate() {
                let Some(pad) = &pads.fingers[finger.index()][s] else { continue };
                let seg = &f.segments[s];
                let mesh = mirror_if_left(finger_pad(pad, pads.resolution, pads.shell_resolution)?, self.side(), spec.side)?;
                // Held where it lies on the bone: within the attachment distance of the bone
                // capsule, or of a shell's inner surface.
                let on_bone = match *pad {
                    FingerPadSpec::Shell { inner_radius, .. } => inner_radius.max(seg.bone_radius),
                    FingerPadSpec::Pulp { .. } => seg.bone_radius,
                };
                let fixed: Vec<usize> = (0..mesh.nodes().len()).filter(|&v| distance_to_axis(&mesh.nodes()[v], seg.length) <= on_bone + attach).collect();
                if fixed.is_empty() {
                    return Err(FemError::Solve(prehensa_sim::fem::SolveError::Input(format!(
                        "pad {}_{seg_name}: no node lies within {attach} m of the bone, nothing holds it (move it onto the bone)",
                        finger.name()
                    ))));
                }
                out.push(Pad {
                    name: format!("{}_{seg_name}_pad", finger.name()),
                    link: format!("{}_{seg_name}", finger.name()),
                    mesh,
                    fixed,
                    material,
                    formulation,
                });
            }
        }
        let half = Vector3::new(spec.palm.length, spec.palm.width, spec.palm.thickness) * 0.5;
        for (name, p) in ["thenar", "hypothenar", "metacarpal"].iter().zip(&pads.palm) {
            let centre = p.centre;
            let mesh = mirror_if_left(TetMesh::ellipsoid(p.semi_axes, pads.resolution)?.mapped(|x| x + centre)?, self.side(), spec.side)?;
            // Nodes inside the palm box, or within the attachment distance of it, are fixed.
            let fixed = (0..mesh.nodes().len()).filter(|&v| mesh.nodes()[v].abs().iter().zip(half.iter()).all(|(x, h)| *x <= h + attach)).collect();
            out.push(Pad { name: format!("{name}_pad"), link: "palm".into(), mesh, fixed, material, formulation });
        }
        Ok(out)
    }
}

/// Where pad compliances are cached: `$PREHENSA_CACHE`, else `$XDG_CACHE_HOME/prehensa`, else
/// `~/.cache/prehensa`, else the system temporary folder.
pub fn default_cache_dir() -> std::path::PathBuf {
    if let Some(dir) = std::env::var_os("PREHENSA_CACHE") {
        return dir.into();
    }
    if let Some(dir) = std::env::var_os("XDG_CACHE_HOME") {
        return std::path::PathBuf::from(dir).join("prehensa");
    }
    if let Some(home) = std::env::var_os("HOME") {
        return std::path::PathBuf::from(home).join(".cache").join("prehensa");
    }
    std::env::temp_dir().join("prehensa")
}

/// The hand's pads as engine pads on articulation `articulation` (its bodies in the hand's link
/// order), names prefixed with `prefix/`, compliances through the cache folder `cache`.
pub fn pad_models(hand: &Hand, articulation: usize, prefix: &str, cache: &std::path::Path) -> Result<Vec<prehensa_sim::world::PadModel>, FemError> {
    let surface = hand.spec().pads.material.surface();
    let mut out = Vec::new();
    for pad in hand.pads()? {
        let (compliance, outcome) = pad.compliance(cache)?;
        if let prehensa_sim::fem::CacheOutcome::Rebuilt { path, problem } = outcome {
            // Not an error (the compliance is right), but the user should know the cache was bad.
            eprintln!("prehensa: pad '{}': cache file {} was {problem}; rebuilt", pad.name, path.display());
        }
        let body = hand.multibody().body_index(&pad.link).expect("pads sit on the hand's links");
        let mut model = prehensa_sim::world::PadModel::new(&format!("{prefix}/{}", pad.name), articulation, body, surface, &pad.mesh, &compliance);
        model.damping_time = PAD_DAMPING_TIME;
        out.push(model);
    }
    Ok(out)
}

impl Pad {
    /// The condensed compliance of the pad's free surface, through the cache folder `cache`
    /// (computed on the first call for this mesh and material, read back afterwards); also says
    /// where it came from.
    pub fn compliance(&self, cache: &std::path::Path) -> Result<(prehensa_sim::fem::SurfaceCompliance, prehensa_sim::fem::CacheOutcome), FemError> {
        Ok(prehensa_sim::fem::SurfaceCompliance::cached(&self.mesh, &self.material, self.formulation, &self.fixed, cache)?)
    }
}

/// A pad's Young's modulus fitted to a measured force–depth curve.
#[derive(Clone, Debug, PartialEq)]
pub struct PadCalibration {
    /// The fitted modulus, Pa.
    pub young: f64,
    /// The model's forces at the measured depths with that modulus, N.
    pub predicted: Vec<f64>,
    /// Root mean square of ln(predicted / measured) over the points with force: how far one
    /// modulus is from the curve's shape.
    pub rms_log_error: f64,
    /// Largest |predicted − measured| / measured.
    pub max_relative_error: f64,
}

/// Fits the pad's modulus to measured (depth m, force N) points of a flat plate pressed on it
/// (as [`pad_compression`]): with the depth imposed and the contact frictionless, the linear
/// model's force is proportional to E (the displacements and contact set do not depend on it), so
/// the least-squares fit in log force is exact: E = E₀ exp(mean ln(F_measured / F₀)).
pub fn calibrate_pad(hand: &Hand, finger: Finger, segment: &str, depths: &[f64], forces: &[f64], plate_angle: f64) -> Result<PadCalibration, FemError> {
    let bad = |what: String| FemError::from(prehensa_sim::fem::SolveError::Input(what));
    if depths.len() != forces.len() || depths.is_empty() {
        return Err(bad(format!("calibration: expected as many forces as depths (got {} and {})", forces.len(), depths.len())));
    }
    if let Some(i) = forces.iter().position(|f| !(f.is_finite() && *f >= 0.0)) {
        return Err(bad(format!("calibration: force {i} ({}) must be finite and non-negative", forces[i])));
    }
    let pad = find_pad(hand, finger, segment)?;
    let model = plate_compression(&pad, depths, plate_angle)?;
    let young = pad.material.young;
    let logs: Vec<f64> = model.iter().zip(forces).filter(|(m, f)| m.force > 0.0 && **f > 0.0).map(|(m, f)| (f / m.force).ln()).collect();
    if logs.is_empty() {
        return Err(bad("calibration: no depth at which both the model and the data carry force".into()));
    }
    let scale = (logs.iter().sum::<f64>() / logs.len() as f64).exp();
    let predicted: Vec<f64> = model.iter().map(|m| m.force * scale).collect();
    let rms_log_error = (logs.iter().map(|l| (l - scale.ln()).powi(2)).sum::<f64>() / logs.len() as f64).sqrt();
    let max_relative_error = predicted.iter().zip(forces).filter(|(_, f)| **f > 0.0).map(|(p, f)| (p - f).abs() / f).fold(0.0, f64::max);
    Ok(PadCalibration { young: young * scale, predicted, rms_log_error, max_relative_error })
}

/// The pad `{finger}_{segment}_pad` of a hand (segment: proximal, middle, distal).
pub fn find_pad(hand: &Hand, finger: Finger, segment: &str) -> Result<Pad, FemError> {
    let name = format!("{}_{segment}_pad", finger.name());
    let pads = hand.pads()?;
    let names = pads.iter().map(|p| p.name.clone()).collect::<Vec<_>>().join(", ");
    pads.into_iter().find(|p| p.name == name).ok_or_else(|| prehensa_sim::fem::SolveError::Input(format!("no pad '{name}' (have: {names})")).into())
}

/// A rigid flat plate pressed onto a pad of a hand from the palmar side ([`plate_compression`]).
pub fn pad_compression(hand: &Hand, finger: Finger, segment: &str, depths: &[f64], plate_angle: f64) -> Result<Vec<IndentationPoint>, FemError> {
    plate_compression(&find_pad(hand, finger, segment)?, depths, plate_angle)
}

/// A rigid flat plate pressed onto a pad from the palmar side (its push direction tilted by
/// `plate_angle` radians from the palmar normal towards the fingertip), frictionless and
/// quasi-static, to each depth past first touch.
pub fn plate_compression(pad: &Pad, depths: &[f64], plate_angle: f64) -> Result<Vec<IndentationPoint>, FemError> {
    if depths.is_empty() || !depths.iter().all(|d| d.is_finite() && *d >= 0.0) || !plate_angle.is_finite() {
        return Err(prehensa_sim::fem::SolveError::Input("depths must be finite and non-negative, the plate angle finite".into()).into());
    }
    // Palmar is −z: the plate moves dorsally (+z), tilted about the flexion axis (y).
    let push = rotation_about_axis(&Vector3::y(), -plate_angle) * Vector3::z();
    let free: Vec<usize> = pad.mesh.boundary_nodes().into_iter().filter(|v| pad.fixed.binary_search(v).is_err()).collect();
    let first = free
        .iter()
        .map(|&v| pad.mesh.nodes()[v])
        .min_by(|a, b| a.dot(&push).total_cmp(&b.dot(&push)))
        .ok_or_else(|| prehensa_sim::fem::SolveError::Input("the pad has no free surface".into()))?;
    let plate = Indenter::Plane { point: first, normal: push };
    Ok(indentation_curve(&pad.mesh, &pad.material, pad.formulation, &pad.fixed, &plate, &push, &free, depths)?)
}
