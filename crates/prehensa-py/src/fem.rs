//! `prehensa.fem`: the native tetrahedral mesh behind `prehensa.fem.TetMesh`.

use crate::convert::{float_array, index_list, value_error};
use nalgebra::Vector3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use prehensa_sim::fem::elasticity::assemble_stiffness;
use prehensa_sim::fem::io::{load_mesh, write_medit};
use prehensa_sim::fem::{solve_static, Formulation, Material, SurfaceCompliance, TetMesh};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

pub(crate) fn fem_error(e: impl std::fmt::Display) -> PyErr {
    value_error(e)
}

pub(crate) fn parse_formulation(f: &str) -> PyResult<Formulation> {
    match f {
        "p1" => Ok(Formulation::P1),
        "anp" => Ok(Formulation::AverageNodalPressure),
        other => Err(value_error(format!("formulation: expected 'p1' (plain constant-strain tetrahedra) or 'anp' (average nodal pressure), got '{other}'"))),
    }
}

/// A sparse matrix as scipy's CSC arrays: column pointers, row indices, values.
type CscArrays<'py> = (Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<f64>>);

/// Node indices and the matrix over them.
type NodesAndMatrix<'py> = (Bound<'py, PyArray1<i64>>, Bound<'py, PyArray2<f64>>);

/// A linear tetrahedral mesh (metres). Build with `sphere`, `ellipsoid`, `box`, `cylindrical_shell`
/// or `load`.
#[pyclass(name = "TetMesh", module = "prehensa.fem", frozen)]
pub(crate) struct PyTetMesh {
    pub(crate) mesh: TetMesh,
}

#[pymethods]
impl PyTetMesh {
    /// A ball of `radius` (m), `resolution` cells across its diameter.
    #[staticmethod]
    fn sphere(radius: f64, resolution: usize) -> PyResult<Self> {
        TetMesh::sphere(radius, resolution).map(|mesh| Self { mesh }).map_err(fem_error)
    }

    /// A capsule shell around the segment from x = −length/2 to length/2, between radii `inner`
    /// and `outer` (m), `resolution` cells through the thickness.
    #[staticmethod]
    fn capsule_shell(inner: f64, outer: f64, length: f64, resolution: usize) -> PyResult<Self> {
        TetMesh::capsule_shell(inner, outer, length, resolution).map(|mesh| Self { mesh }).map_err(fem_error)
    }

    /// An unstructured (Delaunay) ball: `surface` nodes on the sphere, `interior` scattered by `seed`.
    #[staticmethod]
    #[pyo3(signature = (radius, surface, interior, seed = 0))]
    fn sphere_delaunay(radius: f64, surface: usize, interior: usize, seed: u64) -> PyResult<Self> {
        TetMesh::sphere_delaunay(radius, surface, interior, seed).map(|mesh| Self { mesh }).map_err(fem_error)
    }

    /// An unstructured (Delaunay) block of full extents (x, y, z) (m), base at z = 0: its corners
    /// and `interior` nodes scattered by `seed`.
    #[staticmethod]
    #[pyo3(signature = (size_xyz, interior, seed = 0))]
    fn box_delaunay(size_xyz: (f64, f64, f64), interior: usize, seed: u64) -> PyResult<Self> {
        TetMesh::box_delaunay(Vector3::new(size_xyz.0, size_xyz.1, size_xyz.2), interior, seed).map(|mesh| Self { mesh }).map_err(fem_error)
    }

    /// An ellipsoid of semi-axes (a, b, c) (m), `resolution` cells across.
    #[staticmethod]
    fn ellipsoid(semi_axes: (f64, f64, f64), resolution: usize) -> PyResult<Self> {
        TetMesh::ellipsoid(Vector3::new(semi_axes.0, semi_axes.1, semi_axes.2), resolution).map(|mesh| Self { mesh }).map_err(fem_error)
    }

    /// A box of full extents (x, y, z) (m), base at z = 0, centred in x and y, cells of `spacing`.
    #[staticmethod]
    #[pyo3(name = "box")]
    fn box_mesh(size_xyz: (f64, f64, f64), spacing: f64) -> PyResult<Self> {
        TetMesh::box_mesh(Vector3::new(size_xyz.0, size_xyz.1, size_xyz.2), spacing).map(|mesh| Self { mesh }).map_err(fem_error)
    }

    /// A cylindrical shell along x (inner, outer radius, length in m; angular span in rad around −z).
    #[staticmethod]
    #[pyo3(signature = (inner, outer, length, span = std::f64::consts::PI, resolution = 2))]
    fn cylindrical_shell(inner: f64, outer: f64, length: f64, span: f64, resolution: usize) -> PyResult<Self> {
        TetMesh::cylindrical_shell(inner, outer, length, span, resolution).map(|mesh| Self { mesh }).map_err(fem_error)
    }

    /// Reads a MEDIT `.mesh` or Gmsh 4 `.msh` file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        load_mesh(&path).map(|mesh| Self { mesh }).map_err(fem_error)
    }

    /// A mesh from n×3 nodes (m) and m×4 tetrahedra (node indices); checked.
    #[staticmethod]
    fn from_arrays(nodes: &Bound<'_, PyAny>, tets: &Bound<'_, PyAny>) -> PyResult<Self> {
        let np = nodes.py().import("numpy")?;
        let n_arr = np.call_method1("asarray", (nodes, "float64"))?;
        let shape: Vec<usize> = n_arr.getattr("shape")?.extract()?;
        if shape.len() != 2 || shape[1] != 3 {
            return Err(value_error(format!("nodes: expected shape (n, 3), got {shape:?}")));
        }
        let flat = float_array(&n_arr, &shape, "nodes")?;
        let pts: Vec<Vector3<f64>> = flat.chunks(3).map(|c| Vector3::new(c[0], c[1], c[2])).collect();
        let t_list = index_list(tets, flat.len() / 3, "tets")?;
        if t_list.len() % 4 != 0 {
            return Err(value_error("tets: expected shape (m, 4)"));
        }
        let t: Vec<[usize; 4]> = t_list.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
        TetMesh::new_strict(pts, t).map(|mesh| Self { mesh }).map_err(fem_error)
    }

    /// n×3 node positions, m.
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.mesh.nodes();
        Array2::from_shape_fn((n.len(), 3), |(r, c)| n[r][c]).into_pyarray(py)
    }

    /// m×4 tetrahedra (node indices, positively oriented).
    #[getter]
    fn tets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        let t = self.mesh.tets();
        Array2::from_shape_fn((t.len(), 4), |(r, c)| t[r][c] as i64).into_pyarray(py)
    }

    /// Boundary triangles, outward oriented.
    fn boundary_faces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        let f = self.mesh.boundary_faces();
        Array2::from_shape_fn((f.len(), 3), |(r, c)| f[r][c] as i64).into_pyarray(py)
    }

    /// Volume, m³.
    #[getter]
    fn volume(&self) -> f64 {
        self.mesh.volume()
    }

    /// Shape quality: min/max dihedral angle (degrees), min/mean radius ratio.
    fn quality<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let q = self.mesh.quality();
        let d = PyDict::new(py);
        d.set_item("min_dihedral_deg", q.min_dihedral_deg)?;
        d.set_item("max_dihedral_deg", q.max_dihedral_deg)?;
        d.set_item("min_radius_ratio", q.min_radius_ratio)?;
        d.set_item("mean_radius_ratio", q.mean_radius_ratio)?;
        Ok(d)
    }

    /// Global stiffness as CSC arrays (indptr, indices, data) of a 3n×3n node-major matrix.
    #[pyo3(signature = (young, poisson, formulation = "p1"))]
    fn stiffness_csc<'py>(&self, py: Python<'py>, young: f64, poisson: f64, formulation: &str) -> PyResult<CscArrays<'py>> {
        let material = Material::new(young, poisson).map_err(fem_error)?;
        let k = assemble_stiffness(&self.mesh, &material, parse_formulation(formulation)?);
        let (ptr, idx, val) = k.to_csc(3 * self.mesh.nodes().len());
        let to_i64 = |v: Vec<usize>| v.into_iter().map(|x| x as i64).collect::<Vec<_>>();
        Ok((PyArray1::from_vec(py, to_i64(ptr)), PyArray1::from_vec(py, to_i64(idx)), PyArray1::from_vec(py, val)))
    }

    /// Static displacements (n×3) under nodal forces (n×3, N), `fixed_nodes` held at zero.
    #[pyo3(signature = (young, poisson, fixed_nodes, forces, formulation = "p1"))]
    fn solve_static<'py>(
        &self,
        py: Python<'py>,
        young: f64,
        poisson: f64,
        fixed_nodes: &Bound<'py, PyAny>,
        forces: &Bound<'py, PyAny>,
        formulation: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.mesh.nodes().len();
        let material = Material::new(young, poisson).map_err(fem_error)?;
        let fixed = index_list(fixed_nodes, n, "fixed_nodes")?;
        let f = float_array(forces, &[n, 3], "forces")?;
        let forces: Vec<Vector3<f64>> = f.chunks(3).map(|c| Vector3::new(c[0], c[1], c[2])).collect();
        let u = solve_static(&self.mesh, &material, parse_formulation(formulation)?, &fixed, &forces).map_err(fem_error)?;
        Ok(Array2::from_shape_fn((n, 3), |(r, c)| u[r][c]).into_pyarray(py))
    }

    /// Condensed compliance of the free boundary nodes: (node indices, 3m×3m matrix in m/N).
    #[pyo3(signature = (young, poisson, fixed_nodes, formulation = "p1"))]
    fn surface_compliance<'py>(
        &self,
        py: Python<'py>,
        young: f64,
        poisson: f64,
        fixed_nodes: &Bound<'py, PyAny>,
        formulation: &str,
    ) -> PyResult<NodesAndMatrix<'py>> {
        let material = Material::new(young, poisson).map_err(fem_error)?;
        let fixed = index_list(fixed_nodes, self.mesh.nodes().len(), "fixed_nodes")?;
        let c = SurfaceCompliance::compute(&self.mesh, &material, parse_formulation(formulation)?, &fixed).map_err(fem_error)?;
        let m = c.matrix.nrows();
        Ok((PyArray1::from_vec(py, c.nodes.iter().map(|v| *v as i64).collect()), Array2::from_shape_fn((m, m), |(r, col)| c.matrix[(r, col)]).into_pyarray(py)))
    }

    /// The mesh as MEDIT `.mesh` text.
    fn to_medit(&self) -> String {
        write_medit(&self.mesh)
    }
}
