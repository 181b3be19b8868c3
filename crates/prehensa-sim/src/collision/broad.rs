//! Broad phase: sweep and prune over the bodies' world boxes, with a filter for pairs that can
//! never touch (adjacent links of a chain, a pad and its own bone).

use std::collections::BTreeSet;

use super::volumes::Aabb;
use crate::multibody::MultiBody;

/// Buffers of the sweep, reused between calls.
#[derive(Clone, Debug, Default)]
pub struct SweepScratch {
    order: Vec<usize>,
    active: Vec<usize>,
}

/// Pairs `(i, j)`, `i < j`, whose boxes (grown by `margin`) overlap and that `allowed` accepts,
/// sorted; `scratch` is reused between calls.
pub fn sweep_and_prune(boxes: &[Aabb], margin: f64, allowed: impl Fn(usize, usize) -> bool, scratch: &mut SweepScratch, out: &mut Vec<(usize, usize)>) {
    out.clear();
    let SweepScratch { order, active } = scratch;
    order.clear();
    active.clear();
    order.extend(0..boxes.len());
    // Unstable is enough: the index breaks ties (the stable sort would allocate its buffer).
    order.sort_unstable_by(|&a, &b| boxes[a].min[0].total_cmp(&boxes[b].min[0]).then(a.cmp(&b)));
    for &i in order.iter() {
        let lo = boxes[i].min[0] - margin;
        active.retain(|&j| boxes[j].max[0] + margin >= lo);
        for &j in active.iter() {
            let (a, b) = (i.min(j), i.max(j));
            if boxes[a].inflated(margin).overlaps(&boxes[b]) && allowed(a, b) {
                out.push((a, b));
            }
        }
        active.push(i);
    }
    out.sort_unstable();
}

/// Body pairs of one tree that never collide: each body with its parent (they share a joint),
/// and with its grandparent through a massless connector (two coincident joints, as at an MCP).
pub fn adjacent_pairs(body: &MultiBody) -> BTreeSet<(usize, usize)> {
    let mut out = BTreeSet::new();
    for (i, b) in body.bodies().iter().enumerate() {
        if let Some(p) = b.parent {
            out.insert((p.min(i), p.max(i)));
            let parent = &body.bodies()[p];
            if parent.geometries.is_empty() {
                if let Some(g) = parent.parent {
                    out.insert((g.min(i), g.max(i)));
                }
            }
        }
    }
    out
}
