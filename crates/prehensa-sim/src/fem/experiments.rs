//! Virtual material-testing experiments on elastic meshes, quasi-static and frictionless:
//! a rigid plate or ball pressed into a body whose base is fixed (`indent`), and the thesis's
//! elastic sphere pressed onto a rigid plane (`sphere_on_plane`, Fig. IV.109).

use nalgebra::Vector3;

use super::elasticity::{Formulation, Material};
use super::indentation::{indentation_curve, IndentationPoint, Indenter};
use super::mesh::TetMesh;
use super::solve::SolveError;
use super::FemError;

/// The rigid indenter of [`indent`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IndenterShape {
    /// A flat plate covering the whole top.
    Plate,
    /// A ball of the given radius, m, above the centre of the top face.
    Sphere(f64),
}

fn check_depths(depths: &[f64]) -> Result<(), FemError> {
    if depths.is_empty() || !depths.iter().all(|d| d.is_finite() && *d >= 0.0) {
        return Err(SolveError::Input("depths: expected one or more finite, non-negative depths in m".into()).into());
    }
    Ok(())
}

/// Presses a rigid plate or ball down (−z) onto the top of `mesh`, whose lowest nodes are held,
/// to each depth past first touch.
pub fn indent(
    mesh: &TetMesh,
    material: &Material,
    formulation: Formulation,
    indenter: IndenterShape,
    depths: &[f64],
) -> Result<Vec<IndentationPoint>, FemError> {
    check_depths(depths)?;
    let (zmin, zmax) = mesh.nodes().iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[2]), b.max(p[2])));
    let height = zmax - zmin;
    let tol = 1e-9 * height.max(1e-12);
    let fixed: Vec<usize> = (0..mesh.nodes().len()).filter(|&v| mesh.nodes()[v][2] <= zmin + tol).collect();
    let candidates: Vec<usize> = mesh.boundary_nodes().into_iter().filter(|&v| mesh.nodes()[v][2] >= zmax - 0.25 * height).collect();
    let top: Vec<&Vector3<f64>> = candidates.iter().map(|&v| &mesh.nodes()[v]).filter(|p| p[2] >= zmax - tol).collect();
    let centre = top.iter().fold(Vector3::zeros(), |s, p| s + *p) / top.len().max(1) as f64;
    let touch = match indenter {
        IndenterShape::Plate => Indenter::Plane { point: Vector3::new(0.0, 0.0, zmax), normal: -Vector3::z() },
        IndenterShape::Sphere(r) if r > 0.0 => {
            // The ball first touches the highest candidate under it.
            let mut ball = Indenter::Sphere { centre: Vector3::new(centre[0], centre[1], zmax + r), radius: r };
            let first = candidates.iter().map(|&v| ball.distance(&mesh.nodes()[v]).0).fold(f64::INFINITY, f64::min);
            ball = ball.translated(&(-Vector3::z() * first));
            ball
        }
        IndenterShape::Sphere(r) => return Err(SolveError::Input(format!("sphere indenter: radius {r} m must be positive")).into()),
    };
    Ok(indentation_curve(mesh, material, formulation, &fixed, &touch, &-Vector3::z(), &candidates, depths)?)
}

/// Result of [`sphere_on_plane`].
#[derive(Clone, Debug, PartialEq)]
pub struct SphereOnPlane {
    /// The force–depth–area curve.
    pub curve: Vec<IndentationPoint>,
    /// Nodes and tetrahedra of the mesh used.
    pub nodes: usize,
    /// Tetrahedra of the mesh used.
    pub tets: usize,
    /// The sphere's weight, N.
    pub weight: f64,
    /// Imposed displacement at which the contact carries the weight (linear interpolation on
    /// the curve; `None` if the curve does not reach it), m.
    pub weight_depth: Option<f64>,
}

/// How the ball of [`sphere_on_plane`] is meshed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BallMesh {
    /// The structured ball of [`TetMesh::sphere`], `resolution` cells across.
    Structured(usize),
    /// An unstructured (Delaunay) ball of this many nodes, the thesis's proportion of them on
    /// the skin (180 nodes: the thesis's 180 nodes and 200 surface triangles), scattered by `seed`.
    Unstructured {
        /// Nodes in all.
        nodes: usize,
        /// Seed of the interior nodes.
        seed: u64,
    },
}

impl BallMesh {
    /// The mesh of a ball of `radius` centred at the origin.
    pub fn build(self, radius: f64) -> Result<TetMesh, FemError> {
        Ok(match self {
            BallMesh::Structured(resolution) => TetMesh::sphere(radius, resolution)?,
            BallMesh::Unstructured { nodes, seed } => {
                let surface = super::delaunay::sphere_surface_nodes(nodes);
                if nodes < surface + 1 {
                    return Err(SolveError::Input(format!("unstructured ball: {nodes} nodes are too few (at least {} expected)", surface + 1)).into());
                }
                TetMesh::sphere_delaunay(radius, surface, nodes - surface, seed)?
            }
        })
    }
}

/// The thesis's elastic sphere on a rigid plane (§IV.6.1, Fig. IV.109): the plane is pushed up
/// into the sphere, whose top cap (above 0.7 R) is held, by each imposed displacement.
pub fn sphere_on_plane(
    radius: f64,
    ball: BallMesh,
    material: &Material,
    formulation: Formulation,
    density: f64,
    depths: &[f64],
) -> Result<SphereOnPlane, FemError> {
    check_depths(depths)?;
    let mesh = ball.build(radius)?;
    let fixed: Vec<usize> = (0..mesh.nodes().len()).filter(|&v| mesh.nodes()[v][2] > 0.7 * radius).collect();
    let candidates: Vec<usize> = mesh.boundary_nodes().into_iter().filter(|&v| mesh.nodes()[v][2] < -0.3 * radius).collect();
    let zmin = mesh.nodes().iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
    let plane = Indenter::Plane { point: Vector3::new(0.0, 0.0, zmin), normal: Vector3::z() };
    let curve = indentation_curve(&mesh, material, formulation, &fixed, &plane, &Vector3::z(), &candidates, depths)?;
    let weight = density * mesh.volume() * 9.81;
    let weight_depth = curve.windows(2).find(|w| w[0].force <= weight && w[1].force >= weight).map(|w| {
        let t = if w[1].force > w[0].force { (weight - w[0].force) / (w[1].force - w[0].force) } else { 0.0 };
        w[0].depth + t * (w[1].depth - w[0].depth)
    });
    Ok(SphereOnPlane { nodes: mesh.nodes().len(), tets: mesh.tets().len(), curve, weight, weight_depth })
}
