//! The sheet: a rectangular plate that the hands carry and push, built as a chain of rigid
//! segments hinged on its programmed bend lines, so that a bend turns the flanges about the
//! bend line (and a flange rising pushes what holds it through the contact solve).
//!
//! Sheet frame: x along the bend lines (centred on the sheet's width), y across them from the
//! first edge (0) to the far edge (`depth`), z normal, the mid-plane at z = 0. Each hinge lies on
//! the sheet's top face at its bend line (the inner face of a bend that raises the flanges with
//! the top face up): a sharp fold whose inner corner is where the flanges' inner faces meet. A
//! real air bend has an arc of inner radius ri there instead, and its flanges' inner faces meet
//! `ri (1/cos θ − 1)` below the punch tip; so the folded segments lie exactly where the real
//! straight flanges are, and the punch tip clears the fold's corner by that much rather than
//! crushing a rigid sheet (a fold on the mid-plane sat above the tip and was squeezed between
//! punch and die). A hinge's angle is the flanges' rise `π − A` for an included angle `A`,
//! positive when the far flange rises (+z).

use nalgebra::Vector3;
use prehensa_sim::{Body, Geometry, Inertia, Joint, JointKind, MultiBody, Pose, Shape};

/// The largest fold of a hinge, rad (an included angle of 10°).
pub const LARGEST_FOLD: f64 = std::f64::consts::PI - 10.0 * std::f64::consts::PI / 180.0;

/// A sheet to bend (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// Thickness, m.
    pub thickness: f64,
    /// Width along the bend lines, m.
    pub width: f64,
    /// Depth across the bend lines, m.
    pub depth: f64,
    /// Density, kg/m³.
    pub density: f64,
    /// Ultimate tensile strength, Pa.
    pub uts: f64,
    /// The bend lines' distances from the first edge, m, ascending.
    pub bend_lines: Vec<f64>,
    /// Surface material (friction table key).
    pub material: String,
}

/// Why a part cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("part: {0}")]
pub struct PartError(pub String);

impl Part {
    /// Checks sizes and bend lines (inside the sheet, ascending, segments at least twice the
    /// thickness).
    pub fn validate(&self) -> Result<(), PartError> {
        for (what, x) in [("thickness", self.thickness), ("width", self.width), ("depth", self.depth), ("density", self.density), ("uts", self.uts)] {
            if !(x > 0.0 && x.is_finite()) {
                return Err(PartError(format!("{what}: expected a positive finite value, got {x}")));
            }
        }
        let mut last = 0.0;
        for (i, &y) in self.bend_lines.iter().chain(std::iter::once(&self.depth)).enumerate() {
            if !(y - last >= 2.0 * self.thickness) {
                return Err(PartError(format!("bend line {i} at {:.1} mm: expected ascending lines inside the sheet, segments ≥ 2 t", y * 1e3)));
            }
            last = y;
        }
        Ok(())
    }

    /// Mass, kg.
    pub fn mass(&self) -> f64 {
        self.density * self.thickness * self.width * self.depth
    }

    /// The longest flat stretch of the part once bent on its first `bent` lines, m: the widest
    /// gap between its edges and those lines.
    pub fn longest_flat(&self, bent: usize) -> f64 {
        self.edges_at(&self.bend_lines[..bent.min(self.bend_lines.len())]).windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max)
    }

    /// The segments' edges across the sheet: 0, the bend lines, the depth.
    fn edges(&self) -> Vec<f64> {
        self.edges_at(&self.bend_lines)
    }

    /// 0, `lines`, the depth.
    fn edges_at(&self, lines: &[f64]) -> Vec<f64> {
        std::iter::once(0.0).chain(lines.iter().copied()).chain(std::iter::once(self.depth)).collect()
    }

    /// The chain of segments: segment 0 is the root (sheet frame), segment i ≥ 1 hangs on hinge
    /// i − 1 (frame on the bend line, mid-plane), a revolute joint about x.
    pub fn multibody(&self, name: &str) -> Result<MultiBody, PartError> {
        self.validate()?;
        let edges = self.edges();
        let t = self.thickness;
        let mut bodies = Vec::new();
        for i in 0..edges.len() - 1 {
            let (start, end) = (edges[i], edges[i + 1]);
            // Body frames: the root at the sheet frame, the others on their bend line's top face.
            let origin = if i == 0 { 0.0 } else { start };
            let below = if i == 0 { 0.0 } else { -0.5 * t };
            let centre = Vector3::new(0.0, 0.5 * (start + end) - origin, below);
            let size = Vector3::new(self.width, end - start, t);
            let segment = format!("{name}_segment{i}");
            bodies.push(Body {
                name: segment.clone(),
                parent: if i == 0 { None } else { Some(i - 1) },
                joint: if i == 0 {
                    Joint { name: format!("{name}_root"), kind: JointKind::Fixed, placement: Pose::identity() }
                } else {
                    // From the root's mid-plane up to the top face; from a hinge, along it.
                    let (parent_origin, up) = if i == 1 { (0.0, 0.5 * t) } else { (edges[i - 1], 0.0) };
                    Joint {
                        name: format!("{name}_bend{}", i - 1),
                        kind: JointKind::Revolute { axis: Vector3::x(), lower: -LARGEST_FOLD, upper: LARGEST_FOLD },
                        placement: Pose::from_translation(Vector3::new(0.0, start - parent_origin, up)),
                    }
                },
                inertia: Inertia::solid_box(self.density, size, centre),
                geometries: vec![Geometry {
                    name: segment,
                    shape: Shape::Box { half_extents: size * 0.5 },
                    pose: Pose::from_translation(centre),
                    material: self.material.clone(),
                }],
            });
        }
        MultiBody::new(name, bodies).map_err(|e| PartError(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part() -> Part {
        Part { thickness: 0.002, width: 0.5, depth: 0.3, density: 7850.0, uts: 420e6, bend_lines: vec![0.05, 0.2], material: "steel".into() }
    }

    #[test]
    fn chain_of_segments_with_the_sheets_mass() {
        let p = part();
        let mb = p.multibody("sheet").unwrap();
        assert_eq!(mb.bodies().len(), 3);
        assert_eq!(mb.dof(), 2);
        let mass: f64 = mb.bodies().iter().map(|b| b.inertia.mass).sum();
        assert!((mass - p.mass()).abs() < 1e-12 && (p.mass() - 2.355).abs() < 1e-9);
        // Flat: every segment's box lies end to end on the mid-plane.
        let fk = prehensa_sim::kinematics::forward_kinematics(&mb, &[0.0, 0.0]);
        let far = fk[2].compose(&mb.bodies()[2].geometries[0].pose).translation;
        assert!((far - Vector3::new(0.0, 0.25, 0.0)).norm() < 1e-12, "{far}");
        // Folding hinge 0 by +90° stands the rest of the sheet up on the bend line.
        // (The hinge is on the top face, 1 mm above the mid-plane: the segment's centre, 1 mm
        // below its hinge, turns to 1 mm on the far side of the bend line.)
        let fk = prehensa_sim::kinematics::forward_kinematics(&mb, &[std::f64::consts::FRAC_PI_2, 0.0]);
        let up = fk[1].compose(&mb.bodies()[1].geometries[0].pose).translation;
        assert!((up - Vector3::new(0.0, 0.051, 0.076)).norm() < 1e-12, "{up}");
    }

    #[test]
    fn the_longest_flat_stretch_shrinks_as_lines_are_bent() {
        let p = part();
        // Lines at 50 and 200 mm of 300: flat 300, then 250 (50 | 250), then 150 (50 | 150 | 100).
        for (bent, flat) in [(0, 0.3), (1, 0.25), (2, 0.15), (5, 0.15)] {
            assert!((p.longest_flat(bent) - flat).abs() < 1e-12, "{bent}: {}", p.longest_flat(bent));
        }
    }

    #[test]
    fn bad_parts_are_refused() {
        let mut p = part();
        p.bend_lines = vec![0.2, 0.05];
        assert!(p.multibody("s").is_err());
        let mut p = part();
        p.thickness = 0.0;
        assert!(p.validate().unwrap_err().0.contains("thickness"));
    }
}
