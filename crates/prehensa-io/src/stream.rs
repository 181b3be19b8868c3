//! The live stream protocol's world part (docs/viewer.md): what a viewer needs to draw any
//! simulated world — the bodies' shapes and the pads' skins once, then each frame the bodies'
//! poses, the pads' displacements (only the nodes that moved) and the contact forces.
//!
//! Poses go out as `[x, y, z, qx, qy, qz, qw]` (metres, unit quaternion), in `f32`: a viewer
//! draws, it does not integrate.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use prehensa_sim::kinematics::forward_kinematics;
use prehensa_sim::multibody::Shape;
use prehensa_sim::se3::Pose;
use prehensa_sim::step::Contact;
use prehensa_sim::world::{Model, State};
use serde_json::{json, Value};

/// Positions go out to 0.01 mm, quaternion components to 1e-5, pad displacements to 1 µm and
/// forces to 1 mN: what a viewer can show, and a frame about half as long as in full `f32`
/// (JSON prints the shortest decimal that reads back).
const POSITION_STEP: f64 = 1e-5;
const QUATERNION_STEP: f64 = 1e-5;
const DISPLACEMENT_STEP: f64 = 1e-6;
const FORCE_STEP: f64 = 1e-3;

fn rounded(x: f64, step: f64) -> f32 {
    ((x / step).round() * step) as f32
}

/// A pose as `[x, y, z, qx, qy, qz, qw]`.
pub fn pose_array(pose: &Pose) -> [f32; 7] {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(pose.rotation));
    let t = pose.translation;
    let (p, r) = (POSITION_STEP, QUATERNION_STEP);
    [rounded(t.x, p), rounded(t.y, p), rounded(t.z, p), rounded(q.i, r), rounded(q.j, r), rounded(q.k, r), rounded(q.w, r)]
}

fn flat(points: &[Vector3<f64>]) -> Vec<f32> {
    points.iter().flat_map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect()
}

/// A shape as the viewer builds it (`kind` and its dimensions, metres; a mesh whole).
pub fn shape_json(shape: &Shape) -> Value {
    match shape {
        Shape::Capsule { radius, half_length } => json!({"kind": "capsule", "radius": radius, "half_length": half_length}),
        Shape::Box { half_extents } => json!({"kind": "box", "half_extents": [half_extents.x, half_extents.y, half_extents.z]}),
        Shape::Sphere { radius } => json!({"kind": "sphere", "radius": radius}),
        Shape::HalfSpace => json!({"kind": "halfspace"}),
        Shape::Cylinder { radius, half_length } => json!({"kind": "cylinder", "radius": radius, "half_length": half_length}),
        Shape::Mesh(m) => {
            let mesh = m.mesh();
            json!({"kind": "mesh", "name": m.name(), "vertices": flat(mesh.vertices()), "triangles": mesh.triangles().iter().flatten().collect::<Vec<_>>()})
        }
    }
}

/// What does not move: every articulation's bodies with their shapes (in the body frame), and
/// every pad's skin at rest (body frame) with its triangles.
pub fn scene_geometry(model: &Model) -> Value {
    let articulations: Vec<Value> = model
        .articulations
        .iter()
        .map(|a| {
            let bodies: Vec<Value> = a
                .body
                .bodies()
                .iter()
                .map(|b| {
                    let geometries: Vec<Value> = b
                        .geometries
                        .iter()
                        .map(|g| json!({"name": g.name, "shape": shape_json(&g.shape), "pose": pose_array(&g.pose), "material": g.material}))
                        .collect();
                    json!({"name": b.name, "geometries": geometries})
                })
                .collect();
            json!({"name": a.name, "bodies": bodies})
        })
        .collect();
    let pads: Vec<Value> = model
        .pads
        .iter()
        .map(|p| {
            json!({
                "name": p.name, "articulation": p.articulation, "body": p.body, "material": p.material,
                "rest": flat(&p.rest), "triangles": p.skin.triangles().iter().flatten().collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({"articulations": articulations, "pads": pads})
}

/// The moving part of a world at one instant, copied out of the state (cheap: no JSON yet).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WorldFrame {
    /// Simulated time, s.
    pub time: f64,
    /// Per articulation, each body's world pose.
    pub bodies: Vec<Vec<[f32; 7]>>,
    /// Per pad, each skin node's displacement from rest, body frame, m.
    pub pads: Vec<Vec<[f32; 3]>>,
    /// Each carrying contact: its point (m) and the force on its first side (N), world frame.
    pub contacts: Vec<[f32; 6]>,
}

impl WorldFrame {
    /// Refills the frame from `state` and the last step's `contacts` (those carrying less than
    /// `least_force` N are left out: a viewer draws forces, not candidates).
    pub fn capture(&mut self, model: &Model, state: &State, contacts: &[Contact], least_force: f64) {
        self.time = state.time;
        self.bodies.resize_with(model.articulations.len(), Vec::new);
        for ((a, s), out) in model.articulations.iter().zip(&state.articulations).zip(&mut self.bodies) {
            out.clear();
            out.extend(forward_kinematics(&a.body, &s.q).iter().map(|p| pose_array(&s.base_pose.compose(p))));
        }
        self.pads.resize_with(state.pads.len(), Vec::new);
        for (p, out) in state.pads.iter().zip(&mut self.pads) {
            out.clear();
            let s = DISPLACEMENT_STEP;
            out.extend(p.displacement.iter().map(|d| [rounded(d.x, s), rounded(d.y, s), rounded(d.z, s)]));
        }
        self.contacts.clear();
        for c in contacts {
            let f = c.force_vector();
            if f.norm() >= least_force && f.iter().all(|x| x.is_finite()) {
                let (p, n) = (POSITION_STEP, FORCE_STEP);
                self.contacts.push([rounded(c.point.x, p), rounded(c.point.y, p), rounded(c.point.z, p), rounded(f.x, n), rounded(f.y, n), rounded(f.z, n)]);
            }
        }
    }

    /// The bodies' poses, per articulation a flat list of 7 numbers per body.
    pub fn bodies_json(&self) -> Value {
        json!(self.bodies.iter().map(|b| b.iter().flatten().copied().collect::<Vec<f32>>()).collect::<Vec<_>>())
    }

    /// The contacts, a flat list of 6 numbers each (point, force).
    pub fn contacts_json(&self) -> Value {
        json!(self.contacts.iter().flatten().copied().collect::<Vec<f32>>())
    }
}

/// What one viewer has been sent of the pads, so that each frame carries only the skin nodes
/// that moved since (by more than the tolerance).
#[derive(Clone, Debug, Default)]
pub struct PadDiff {
    sent: Vec<Vec<[f32; 3]>>,
}

impl PadDiff {
    /// A viewer that has been sent nothing (its first frame carries every displaced node).
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets what was sent (a new scene).
    pub fn reset(&mut self) {
        self.sent.clear();
    }

    /// The nodes of `pads` that moved by more than `tolerance` (m) from what this viewer was
    /// sent: `[{"pad": i, "nodes": [n, …], "d": [x, y, z, …]}]`, remembered as sent.
    pub fn changes(&mut self, pads: &[Vec<[f32; 3]>], tolerance: f32) -> Value {
        self.sent.resize_with(pads.len(), Vec::new);
        let mut out = Vec::new();
        for (i, (now, sent)) in pads.iter().zip(&mut self.sent).enumerate() {
            if sent.len() != now.len() {
                *sent = vec![[0.0; 3]; now.len()];
            }
            let (mut nodes, mut d) = (Vec::new(), Vec::new());
            for (n, (p, s)) in now.iter().zip(sent.iter_mut()).enumerate() {
                let moved = (0..3).map(|k| (p[k] - s[k]).abs()).fold(0.0f32, f32::max);
                if moved > tolerance {
                    *s = *p;
                    nodes.push(n);
                    d.extend_from_slice(p);
                }
            }
            if !nodes.is_empty() {
                out.push(json!({"pad": i, "nodes": nodes, "d": d}));
            }
        }
        Value::Array(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pose_goes_out_as_position_and_unit_quaternion() {
        let rotation = prehensa_sim::se3::rotation_about_axis(&Vector3::z(), std::f64::consts::FRAC_PI_2);
        let p = pose_array(&Pose::new(rotation, Vector3::new(1.0, 2.0, 3.0)));
        let half = std::f32::consts::FRAC_1_SQRT_2;
        assert_eq!(&p[..3], &[1.0, 2.0, 3.0]);
        for (got, want) in p[3..].iter().zip([0.0, 0.0, half, half]) {
            assert!((got - want).abs() < 1e-5, "{p:?}");
        }
        // Short in JSON: 0.01 mm and 1e-5 steps print as such.
        let text = serde_json::to_string(&pose_array(&Pose::from_translation(Vector3::new(0.123456789, -0.5, 1.0 / 3.0)))).unwrap();
        assert_eq!(text, "[0.12346,-0.5,0.33333,0.0,0.0,0.0,1.0]");
    }

    #[test]
    fn only_moved_pad_nodes_are_sent_again() {
        let mut diff = PadDiff::new();
        let mut pads = vec![vec![[0.0f32; 3]; 4]];
        assert_eq!(diff.changes(&pads, 1e-5), json!([]));
        pads[0][2] = [1e-3, 0.0, 0.0];
        assert_eq!(diff.changes(&pads, 1e-5), json!([{"pad": 0, "nodes": [2], "d": [1e-3f32, 0.0, 0.0]}]));
        assert_eq!(diff.changes(&pads, 1e-5), json!([]), "sent once");
        pads[0][2] = [1e-3 + 1e-6, 0.0, 0.0];
        assert_eq!(diff.changes(&pads, 1e-5), json!([]), "below the tolerance");
        diff.reset();
        assert_eq!(diff.changes(&pads, 1e-5)[0]["nodes"], json!([2]), "a new viewer gets it all");
    }
}
