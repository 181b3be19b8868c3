//! Reading and writing the human-editable TOML hand model file.
//!
//! The file speaks millimetres and degrees (the unit is in every key's name); everything is
//! converted to metres and radians on reading. Reading checks every field and reports every
//! problem at once — missing and unknown keys, wrong types, non-positive sizes, inverted limits —
//! each with the file and the dotted field path.

use std::fmt::Write;
use std::path::Path;

use nalgebra::Vector3;
use prehensa_sim::config::{ConfigError, Problem, Reader};
use toml::{Table, Value};

use crate::anatomy::{Finger, Side};
use crate::spec::{FingerPadSpec, FingerSpec, HandSpec, PadMaterial, PadsSpec, PalmPadSpec, PalmSpec, SegmentSpec};

/// What these files are called in messages.
const WHAT: &str = "hand model";

const TOP_KEYS: [&str; 10] = ["name", "side", "tissue_density_kg_m3", "palm", "thumb", "index", "middle", "ring", "little", "pads"];
const PAD_KEYS: [&str; 11] = ["material", "young_kpa", "resolution", "shell_resolution", "attach_mm", "palm", "thumb", "index", "middle", "ring", "little"];
const PULP_KEYS: [&str; 3] = ["kind", "centre_mm", "semi_axes_mm"];
const SHELL_KEYS: [&str; 6] = ["kind", "start_mm", "length_mm", "inner_radius_mm", "outer_radius_mm", "arc_deg"];
const PALM_PADS: [&str; 3] = ["thenar", "hypothenar", "metacarpal"];
const PALM_KEYS: [&str; 3] = ["length_mm", "width_mm", "thickness_mm"];
const SEGMENT_KEYS: [&str; 3] = ["length_mm", "bone_radius_mm", "flesh_radius_mm"];

fn read_segment(r: &mut Reader, finger_table: &Table, prefix: &str, name: &str) -> Option<SegmentSpec> {
    let t = r.table(finger_table, prefix, name)?;
    let p = Reader::path(prefix, name);
    r.unknown_keys(t, &p, &SEGMENT_KEYS);
    let length = r.positive(t, &p, "length_mm", "length in mm");
    let bone = r.positive(t, &p, "bone_radius_mm", "radius in mm");
    let flesh = r.positive(t, &p, "flesh_radius_mm", "radius in mm");
    if let (Some(b), Some(f)) = (bone, flesh) {
        if b > f {
            r.problem(&Reader::path(&p, "bone_radius_mm"), format!("bone radius {b} mm exceeds the flesh radius {f} mm"));
            return None;
        }
    }
    Some(SegmentSpec { length: length? * 1e-3, bone_radius: bone? * 1e-3, flesh_radius: flesh? * 1e-3 })
}

fn read_finger(r: &mut Reader, root: &Table, finger: Finger) -> Option<FingerSpec> {
    let prefix = finger.name();
    let t = r.table(root, "", prefix)?;
    let segment_names = finger.segment_names();
    let joint_keys = finger.joint_keys();
    let mut allowed = vec!["base_position_mm", "base_rpy_deg", "limits_deg"];
    allowed.extend(segment_names);
    r.unknown_keys(t, prefix, &allowed);
    let base_position = r.numbers::<3>(t, prefix, "base_position_mm");
    let base_rpy = r.numbers::<3>(t, prefix, "base_rpy_deg");
    let segments: Vec<Option<SegmentSpec>> = segment_names.iter().map(|s| read_segment(r, t, prefix, s)).collect();
    let mut limits = Vec::new();
    if let Some(lt) = r.table(t, prefix, "limits_deg") {
        let lp = Reader::path(prefix, "limits_deg");
        r.unknown_keys(lt, &lp, &joint_keys);
        for key in joint_keys {
            let pair = r.numbers::<2>(lt, &lp, key);
            if let Some([lo, hi]) = pair {
                if lo > hi {
                    r.problem(&Reader::path(&lp, key), format!("lower limit {lo}° is above upper limit {hi}°"));
                    limits.push(None);
                    continue;
                }
                if lo < -180.0 || hi > 180.0 {
                    r.problem(&Reader::path(&lp, key), format!("limits [{lo}, {hi}]° leave [-180, 180]°"));
                    limits.push(None);
                    continue;
                }
            }
            limits.push(pair.map(|[lo, hi]| (lo.to_radians(), hi.to_radians())));
        }
    }
    let segments: Vec<SegmentSpec> = segments.into_iter().collect::<Option<_>>()?;
    let limits: Vec<(f64, f64)> = limits.into_iter().collect::<Option<_>>()?;
    Some(FingerSpec {
        finger,
        base_position: Vector3::from(base_position?) * 1e-3,
        base_rpy: Vector3::from(base_rpy?).map(f64::to_radians),
        segments: segments.try_into().ok()?,
        limits: limits.try_into().ok()?,
    })
}

/// Parses model-file text; `file` names it in errors.
pub fn parse_hand_spec(text: &str, file: &str) -> Result<HandSpec, ConfigError> {
    let root: Table = Reader::parse(text).map_err(|p| ConfigError { file: file.into(), what: WHAT, problems: vec![p] })?;
    let mut r = Reader::new();
    r.unknown_keys(&root, "", &TOP_KEYS);
    let name = r.string(&root, "", "name");
    let side = r.choice(&root, "", "side", None, Side::parse, "\"right\" or \"left\"");
    let density = r.positive(&root, "", "tissue_density_kg_m3", "density in kg/m³");
    let palm = r.table(&root, "", "palm").and_then(|t| {
        r.unknown_keys(t, "palm", &PALM_KEYS);
        let length = r.positive(t, "palm", "length_mm", "length in mm");
        let width = r.positive(t, "palm", "width_mm", "width in mm");
        let thickness = r.positive(t, "palm", "thickness_mm", "thickness in mm");
        Some(PalmSpec { length: length? * 1e-3, width: width? * 1e-3, thickness: thickness? * 1e-3 })
    });
    let fingers: Vec<Option<FingerSpec>> = Finger::ALL.iter().map(|&f| read_finger(&mut r, &root, f)).collect();
    let finger_pads = read_finger_pads(&mut r, &root);
    let pads = read_pads(&mut r, &root);
    r.finish(file, WHAT)?;
    let fingers: [FingerSpec; 5] =
        fingers.into_iter().map(|f| f.expect("no problems means every finger was read")).collect::<Vec<_>>().try_into().expect("five fingers");
    let mut pads = pads.expect("checked");
    // A segment the file gives no pad for gets the thesis's, from its size.
    let derived = PadsSpec::derived_finger_pads(&fingers);
    pads.fingers = std::array::from_fn(|f| std::array::from_fn(|s| finger_pads[f][s].unwrap_or(derived[f][s])));
    Ok(HandSpec {
        name: name.expect("checked"),
        side: side.expect("checked"),
        tissue_density: density.expect("checked"),
        palm: palm.expect("checked"),
        fingers,
        pads,
    })
}

/// The `[pads.<finger>.<segment>]` tables: `kind = "pulp"` (`centre_mm`, `semi_axes_mm`),
/// `"shell"` (`start_mm`, `length_mm`, `inner_radius_mm`, `outer_radius_mm`, `arc_deg`) or
/// `"none"`; `None` where the file has no table (the thesis's pad is derived then).
fn read_finger_pads(r: &mut Reader, root: &Table) -> [[Option<Option<FingerPadSpec>>; 3]; 5] {
    let mut out = [[None; 3]; 5];
    let Some(Value::Table(pads)) = root.get("pads") else { return out };
    for finger in Finger::ALL {
        let Some(value) = pads.get(finger.name()) else { continue };
        let prefix = format!("pads.{}", finger.name());
        let Value::Table(ft) = value else {
            r.problem(&prefix, format!("expected a table of segment pads, got {}", value.type_str()));
            continue;
        };
        r.unknown_keys(ft, &prefix, &finger.segment_names());
        for (s, seg) in finger.segment_names().iter().enumerate() {
            let Some(t) = r.table_if_present(ft, &prefix, seg) else { continue };
            let p = Reader::path(&prefix, seg);
            let kind = r.choice(t, &p, "kind", None, |k| ["pulp", "shell", "none"].contains(&k).then(|| k.to_string()), "\"pulp\", \"shell\" or \"none\"");
            out[finger.index()][s] = match kind.as_deref() {
                Some("none") => {
                    r.unknown_keys(t, &p, &["kind"]);
                    Some(None)
                }
                Some("pulp") => {
                    r.unknown_keys(t, &p, &PULP_KEYS);
                    let centre = r.numbers::<3>(t, &p, "centre_mm");
                    let axes = r.numbers::<3>(t, &p, "semi_axes_mm");
                    if let Some(a) = axes.filter(|a| a.iter().any(|x| *x <= 0.0)) {
                        r.problem(&format!("{p}.semi_axes_mm"), format!("expected three positive semi-axes in mm, got {a:?}"));
                        continue;
                    }
                    centre.zip(axes).map(|(c, a)| Some(FingerPadSpec::Pulp { centre: Vector3::from(c) * 1e-3, semi_axes: Vector3::from(a) * 1e-3 }))
                }
                Some(_) => {
                    r.unknown_keys(t, &p, &SHELL_KEYS);
                    let start = r.number(t, &p, "start_mm");
                    let length = r.positive(t, &p, "length_mm", "length in mm");
                    let inner = r.positive(t, &p, "inner_radius_mm", "radius in mm");
                    let outer = r.positive(t, &p, "outer_radius_mm", "radius in mm");
                    let arc = r.positive(t, &p, "arc_deg", "angle in degrees");
                    if let (Some(i), Some(o)) = (inner, outer) {
                        if o <= i {
                            r.problem(&format!("{p}.outer_radius_mm"), format!("expected more than inner_radius_mm ({i}), got {o}"));
                            continue;
                        }
                    }
                    if let Some(a) = arc.filter(|a| *a > 360.0) {
                        r.problem(&format!("{p}.arc_deg"), format!("expected at most 360°, got {a}"));
                        continue;
                    }
                    match (start, length, inner, outer, arc) {
                        (Some(st), Some(l), Some(i), Some(o), Some(a)) => Some(Some(FingerPadSpec::Shell {
                            start: st * 1e-3,
                            length: l * 1e-3,
                            inner_radius: i * 1e-3,
                            outer_radius: o * 1e-3,
                            arc: a.to_radians(),
                        })),
                        _ => None,
                    }
                }
                None => None,
            };
        }
    }
    out
}

fn read_count(r: &mut Reader, t: &Table, prefix: &str, key: &str, range: std::ops::RangeInclusive<usize>) -> Option<usize> {
    let x = r.number(t, prefix, key)?;
    if x.fract() == 0.0 && range.contains(&(x as usize)) && x >= 0.0 {
        Some(x as usize)
    } else {
        r.problem(&Reader::path(prefix, key), format!("expected a whole number in {}…{}, got {x}", range.start(), range.end()));
        None
    }
}

fn read_pads(r: &mut Reader, root: &Table) -> Option<PadsSpec> {
    let t = r.table(root, "", "pads")?;
    r.unknown_keys(t, "pads", &PAD_KEYS);
    let material = r.choice(t, "pads", "material", None, PadMaterial::parse, "\"human\" or \"rubber\"");
    let resolution = read_count(r, t, "pads", "resolution", 2..=40);
    let shell_resolution = read_count(r, t, "pads", "shell_resolution", 1..=20);
    let attach = r.positive(t, "pads", "attach_mm", "distance in mm");
    let young = if t.contains_key("young_kpa") { r.positive(t, "pads", "young_kpa", "Young's modulus in kPa").map(|e| Some(e * 1e3)) } else { Some(None) };
    let palm = r.table(t, "pads", "palm").and_then(|pt| {
        r.unknown_keys(pt, "pads.palm", &PALM_PADS);
        let pads: Vec<Option<PalmPadSpec>> = PALM_PADS
            .iter()
            .map(|name| {
                let p = format!("pads.palm.{name}");
                let e = r.table(pt, "pads.palm", name)?;
                r.unknown_keys(e, &p, &["centre_mm", "semi_axes_mm"]);
                let centre = r.numbers::<3>(e, &p, "centre_mm");
                let axes = r.numbers::<3>(e, &p, "semi_axes_mm");
                if let Some(a) = axes {
                    if a.iter().any(|x| *x <= 0.0) {
                        r.problem(&format!("{p}.semi_axes_mm"), format!("expected three positive semi-axes in mm, got {a:?}"));
                        return None;
                    }
                }
                Some(PalmPadSpec { centre: Vector3::from(centre?) * 1e-3, semi_axes: Vector3::from(axes?) * 1e-3 })
            })
            .collect();
        let pads: Vec<PalmPadSpec> = pads.into_iter().collect::<Option<_>>()?;
        pads.try_into().ok()
    });
    // The finger pads are read by `read_finger_pads` and filled in once the fingers are known.
    Some(PadsSpec {
        material: material?,
        young: young?,
        resolution: resolution?,
        shell_resolution: shell_resolution?,
        attach_distance: attach? * 1e-3,
        palm: palm?,
        fingers: [[None; 3]; 5],
    })
}

/// Reads and checks a model file.
pub fn load_hand_spec(path: &Path) -> Result<HandSpec, ConfigError> {
    let file = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => parse_hand_spec(&text, &file),
        Err(e) => Err(ConfigError { file, what: WHAT, problems: vec![Problem { field: "(file)".into(), message: format!("cannot read: {e}") }] }),
    }
}

/// Writes a spec as a model file that [`parse_hand_spec`] reads back (to 1e-9 mm and degrees).
pub fn write_hand_spec(spec: &HandSpec) -> String {
    let mut out = String::new();
    // Rounded to 1e-9 of the file's unit so that 58.7 mm is written 58.7, not 58.699999999999996.
    let tidy = |x: f64| (x * 1e9).round() / 1e9;
    let mm = |x: f64| tidy(x * 1e3);
    let deg = |x: f64| tidy(x.to_degrees());
    let _ = writeln!(out, "# Prehensa hand model. Lengths in millimetres, angles in degrees, density in kg/m³.");
    let _ = writeln!(out, "# Palm frame: origin at the centre of the palm box, x towards the fingers, z dorsal,");
    let _ = writeln!(out, "# y = z × x (towards the thumb on a right hand). Finger rest frames: x along the finger,");
    let _ = writeln!(out, "# flexion about +y (positive curls towards the palm), abduction about +z.");
    let _ = writeln!(out, "name = \"{}\"\nside = \"{}\"\ntissue_density_kg_m3 = {}\n", spec.name, spec.side, spec.tissue_density);
    let p = &spec.palm;
    let _ = writeln!(out, "[palm]\nlength_mm = {}\nwidth_mm = {}\nthickness_mm = {}", mm(p.length), mm(p.width), mm(p.thickness));
    let pads = &spec.pads;
    let _ = writeln!(out, "\n[pads]\nmaterial = \"{}\"", pads.material.as_str());
    if let Some(e) = pads.young {
        let _ = writeln!(out, "young_kpa = {}", tidy(e * 1e-3));
    }
    let _ = writeln!(out, "resolution = {}\nshell_resolution = {}\nattach_mm = {}", pads.resolution, pads.shell_resolution, mm(pads.attach_distance));
    for (name, p) in PALM_PADS.iter().zip(&pads.palm) {
        let c = p.centre.map(mm);
        let a = p.semi_axes.map(mm);
        let _ = writeln!(out, "[pads.palm.{name}]\ncentre_mm = [{}, {}, {}]\nsemi_axes_mm = [{}, {}, {}]", c[0], c[1], c[2], a[0], a[1], a[2]);
    }
    for finger in Finger::ALL {
        for (seg, pad) in finger.segment_names().iter().zip(&pads.fingers[finger.index()]) {
            let head = format!("[pads.{}.{seg}]", finger.name());
            let _ = match pad {
                None => writeln!(out, "{head}\nkind = \"none\""),
                Some(FingerPadSpec::Pulp { centre, semi_axes }) => {
                    let (c, a) = (centre.map(mm), semi_axes.map(mm));
                    writeln!(out, "{head}\nkind = \"pulp\"\ncentre_mm = [{}, {}, {}]\nsemi_axes_mm = [{}, {}, {}]", c[0], c[1], c[2], a[0], a[1], a[2])
                }
                Some(FingerPadSpec::Shell { start, length, inner_radius, outer_radius, arc }) => writeln!(
                    out,
                    "{head}\nkind = \"shell\"\nstart_mm = {}\nlength_mm = {}\ninner_radius_mm = {}\nouter_radius_mm = {}\narc_deg = {}",
                    mm(*start),
                    mm(*length),
                    mm(*inner_radius),
                    mm(*outer_radius),
                    deg(*arc)
                ),
            };
        }
    }
    for f in &spec.fingers {
        let name = f.finger.name();
        let b = f.base_position.map(mm);
        let rpy = f.base_rpy.map(deg);
        let _ = writeln!(out, "\n[{name}]\nbase_position_mm = [{}, {}, {}]\nbase_rpy_deg = [{}, {}, {}]", b[0], b[1], b[2], rpy[0], rpy[1], rpy[2]);
        for (seg, s) in f.finger.segment_names().iter().zip(&f.segments) {
            let _ =
                writeln!(out, "{seg} = {{ length_mm = {}, bone_radius_mm = {}, flesh_radius_mm = {} }}", mm(s.length), mm(s.bone_radius), mm(s.flesh_radius));
        }
        let _ = writeln!(out, "[{name}.limits_deg]");
        for (key, (lo, hi)) in f.finger.joint_keys().iter().zip(&f.limits) {
            let _ = writeln!(out, "{key} = [{}, {}]", deg(*lo), deg(*hi));
        }
    }
    out
}
