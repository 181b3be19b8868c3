//! Contact forces gathered per pad and per finger, for the viewer, the report and grasp analysis.

use prehensa_sim::step::{ContactStatus, StepReport};
use prehensa_sim::world::Model;

/// The forces on one pad (or one finger, or the palm) over a step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ForceSum {
    /// Pad name (`hand/index_distal_pad`) or finger name (`hand/index`, `hand/palm`).
    pub name: String,
    /// Sum of the normal forces, N.
    pub normal: f64,
    /// Magnitude of the summed friction force vector, N.
    pub tangential: f64,
    /// Contacts carrying force.
    pub contacts: usize,
    /// Of which sliding.
    pub slipping: usize,
}

/// Per-pad sums of a step's contacts, in model pad order (a pad–pad contact counts on both pads,
/// with its force on each).
pub fn pad_forces(model: &Model, report: &StepReport) -> Vec<ForceSum> {
    let mut out: Vec<ForceSum> = model.pads.iter().map(|p| ForceSum { name: p.name.clone(), ..Default::default() }).collect();
    let mut friction = vec![nalgebra::Vector3::zeros(); out.len()];
    for c in report.contacts.iter().filter(|c| c.status != ContactStatus::Open) {
        let f = c.tangents.0 * c.friction[0] + c.tangents.1 * c.friction[1];
        for (pad, sign) in c.pad.map(|(p, _)| (p, 1.0)).into_iter().chain(c.other_pad.map(|(p, _)| (p, -1.0))) {
            out[pad].normal += c.force;
            friction[pad] += f * sign;
            out[pad].contacts += 1;
            out[pad].slipping += usize::from(c.status == ContactStatus::Slip);
        }
    }
    for (o, f) in out.iter_mut().zip(&friction) {
        o.tangential = f.norm();
    }
    out
}

/// Per-finger sums over the pads (`{hand}/{finger}` from pad names `{hand}/{finger}_…_pad`;
/// the palm pads gather under `{hand}/palm`); `tangential` is the sum of the pads' friction
/// magnitudes.
pub fn finger_forces(model: &Model, report: &StepReport) -> Vec<ForceSum> {
    let mut out: Vec<ForceSum> = Vec::new();
    for p in pad_forces(model, report) {
        let (hand, pad) = p.name.split_once('/').unwrap_or(("", p.name.as_str()));
        let finger = crate::anatomy::Finger::ALL.iter().map(|f| f.name()).find(|f| pad.starts_with(&format!("{f}_"))).unwrap_or("palm");
        let name = format!("{hand}/{finger}");
        match out.iter_mut().find(|o| o.name == name) {
            Some(o) => {
                o.normal += p.normal;
                o.tangential += p.tangential;
                o.contacts += p.contacts;
                o.slipping += p.slipping;
            }
            None => out.push(ForceSum { name, ..p }),
        }
    }
    out
}
