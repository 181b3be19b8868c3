//! Turning a [`HandSpec`] into a domain-free multibody: bodies, joints, capsules, masses.
//!
//! Per finger the chain is `palm → (a/a) → connector → (f/e) → segment 1 → segment 2 →
//! segment 3 → tip`, joint frames at the joint centres, x along each segment. The palm's
//! long-finger metacarpals are part of the palm box (thesis §III.2).

use nalgebra::{Matrix3, Vector3};
use prehensa_sim::{Body, Geometry, Inertia, Joint, JointKind, MultiBody, Pose, Shape};

use crate::anatomy::{tip_name, Finger, Side};
use crate::spec::HandSpec;

/// Abduction about +z and flexion about +y of the finger frame (positive flexion curls the
/// finger towards −z, the palmar side).
/// Surface material of the hand's rigid shapes (friction table key).
pub const SKIN: &str = "skin";

const ABDUCTION_AXIS: Vector3<f64> = Vector3::new(0.0, 0.0, 1.0);
const FLEXION_AXIS: Vector3<f64> = Vector3::new(0.0, 1.0, 0.0);

fn revolute(axis: Vector3<f64>, (lower, upper): (f64, f64)) -> JointKind {
    JointKind::Revolute { axis, lower, upper }
}

/// The multibody of `spec` for `side`; the other side of the described one is its mirror image.
pub fn build_multibody(spec: &HandSpec, side: Side) -> MultiBody {
    let mut bodies = Vec::new();
    let palm = &spec.palm;
    let palm_size = Vector3::new(palm.length, palm.width, palm.thickness);
    bodies.push(Body {
        name: "palm".into(),
        parent: None,
        joint: Joint { name: "palm_root".into(), kind: JointKind::Fixed, placement: Pose::identity() },
        inertia: Inertia::solid_box(spec.tissue_density, palm_size, Vector3::zeros()),
        geometries: vec![Geometry {
            name: "palm_box".into(),
            shape: Shape::Box { half_extents: palm_size * 0.5 },
            pose: Pose::identity(),
            material: SKIN.into(),
        }],
    });
    for finger in Finger::ALL {
        let f = spec.finger(finger);
        let name = finger.name();
        let keys = finger.joint_keys();
        let connector = bodies.len();
        bodies.push(Body {
            name: finger.connector_name(),
            parent: Some(0),
            joint: Joint {
                name: format!("{name}_{}", keys[0]),
                kind: revolute(ABDUCTION_AXIS, f.limits[0]),
                placement: Pose::from_xyz_rpy(f.base_position, f.base_rpy),
            },
            inertia: Inertia::zero(),
            geometries: vec![],
        });
        let mut parent = connector;
        let mut offset = 0.0;
        for (s, seg_name) in finger.segment_names().iter().enumerate() {
            let seg = &f.segments[s];
            bodies.push(Body {
                name: format!("{name}_{seg_name}"),
                parent: Some(parent),
                joint: Joint {
                    name: format!("{name}_{}", keys[s + 1]),
                    kind: revolute(FLEXION_AXIS, f.limits[s + 1]),
                    placement: Pose::from_translation(Vector3::new(offset, 0.0, 0.0)),
                },
                inertia: Inertia::solid_cylinder_along_x(spec.tissue_density, seg.flesh_radius, seg.length),
                geometries: vec![Geometry {
                    name: format!("{name}_{seg_name}_bone"),
                    shape: Shape::Capsule { radius: seg.bone_radius, half_length: 0.5 * seg.length },
                    pose: Pose::new(Matrix3::identity(), Vector3::new(0.5 * seg.length, 0.0, 0.0)),
                    material: SKIN.into(),
                }],
            });
            parent = bodies.len() - 1;
            offset = seg.length;
        }
        bodies.push(Body {
            name: tip_name(finger),
            parent: Some(parent),
            joint: Joint { name: format!("{name}_tip_fixed"), kind: JointKind::Fixed, placement: Pose::from_translation(Vector3::new(offset, 0.0, 0.0)) },
            inertia: Inertia::zero(),
            geometries: vec![],
        });
    }
    let model_name = format!("prehensa_{}_hand", side);
    let described = MultiBody::new(model_name.clone(), bodies).expect("a validated hand spec builds a valid tree");
    if side == spec.side {
        described
    } else {
        described.mirrored_y(model_name)
    }
}
