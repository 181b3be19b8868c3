//! Python bindings: the `prehensa._native` module behind the `prehensa` package.
//!
//! Arrays go in as anything numpy can turn into float64 and come out as numpy arrays; errors are
//! raised as `ValueError` with the library's message (file, field, what was expected).

use std::path::PathBuf;

use nalgebra::{Matrix4, Vector3, Vector6};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use prehensa_hand::anatomy::FINGER_DOF;
use prehensa_hand::controllers::FingerControl;
use prehensa_hand::experiments::finger_flexion::finger_flexion as hand_finger_flexion;
use prehensa_hand::experiments::pinch::Pinch;
use prehensa_hand::experiments::power_grasp::PowerGrasp;
use prehensa_hand::gains;
use prehensa_hand::grasp_forces::{finger_forces, pad_forces, ForceSum};
use prehensa_hand::model_file::write_hand_spec;
use prehensa_hand::pads::pad_compression as hand_pad_compression;
use prehensa_hand::scene::{shape_inertia, BodyShape, DeviceCoupling, Scene, SceneBody, SceneFixed};
use prehensa_hand::simulation::Simulation;
use prehensa_hand::{Finger, Hand, Sex, Side};
use prehensa_sim::collision::MeshShape;
use prehensa_sim::experiments::incline::Incline;
use prehensa_sim::export::{to_mjcf, to_urdf};
use prehensa_sim::fem::elasticity::assemble_stiffness;
use prehensa_sim::fem::experiments::{indent as fem_indent, sphere_on_plane as fem_sphere_on_plane, BallMesh, IndenterShape};
use prehensa_sim::fem::indentation::IndentationPoint;
use prehensa_sim::fem::io::{load_mesh, write_medit};
use prehensa_sim::fem::{solve_static, Formulation, Material, SurfaceCompliance, TetMesh};
use prehensa_sim::friction::FrictionCoefficients;
use prehensa_sim::step::{ContactStatus, StepReport};
use prehensa_sim::{Pose, Shape};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyDict};

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A float64 array of an expected shape from any array-like; `what` names the argument.
fn float_array(obj: &Bound<'_, PyAny>, shape: &[usize], what: &str) -> PyResult<Vec<f64>> {
    let np = obj.py().import("numpy")?;
    let arr = np.call_method1("asarray", (obj, "float64")).map_err(|e| value_error(format!("{what}: {e}")))?;
    let got: Vec<usize> = arr.getattr("shape")?.extract()?;
    if got != shape {
        return Err(value_error(format!("{what}: expected shape {shape:?}, got {got:?}")));
    }
    let flat: Vec<f64> = arr.call_method0("ravel")?.call_method0("tolist")?.extract()?;
    Ok(flat)
}

fn parse_side(side: &str) -> PyResult<Side> {
    Side::parse(side).ok_or_else(|| value_error(format!("side: expected 'right' or 'left', got '{side}'")))
}

fn matrix4(py: Python<'_>, m: nalgebra::Matrix4<f64>) -> Bound<'_, PyArray2<f64>> {
    Array2::from_shape_fn((4, 4), |(r, c)| m[(r, c)]).into_pyarray(py)
}

/// A human hand: 20 finger joints on a palm, kinematics in the palm frame (metres, radians).
#[pyclass(name = "Hand", module = "prehensa", frozen)]
struct PyHand {
    hand: Hand,
}

#[pymethods]
impl PyHand {
    /// The bundled default hand (thesis Tables III.2 and III.3).
    #[staticmethod]
    #[pyo3(signature = (side = "right"))]
    fn default(side: &str) -> PyResult<Self> {
        Ok(Self { hand: Hand::default_hand(parse_side(side)?) })
    }

    /// A hand from a hand length in metres, or from sex ('male'/'female') and percentile (1–99).
    #[staticmethod]
    #[pyo3(signature = (side = "right", hand_length = None, sex = None, percentile = None))]
    fn from_anthropometry(side: &str, hand_length: Option<f64>, sex: Option<&str>, percentile: Option<f64>) -> PyResult<Self> {
        let side = parse_side(side)?;
        let sex_percentile = match (sex, percentile) {
            (Some(s), Some(p)) => Some((Sex::parse(s).ok_or_else(|| value_error(format!("sex: expected 'male' or 'female', got '{s}'")))?, p)),
            (None, None) => None,
            _ => return Err(value_error("sex and percentile go together")),
        };
        if hand_length.is_some() && sex_percentile.is_some() {
            return Err(value_error("give either hand_length or sex and percentile, not both"));
        }
        Hand::from_anthropometry(side, hand_length, sex_percentile).map(|hand| Self { hand }).map_err(value_error)
    }

    /// Loads a TOML model file; `side` overrides the file's own.
    #[staticmethod]
    #[pyo3(signature = (path, side = None))]
    fn load(path: PathBuf, side: Option<&str>) -> PyResult<Self> {
        let side = side.map(parse_side).transpose()?;
        Hand::load(&path, side).map(|hand| Self { hand }).map_err(value_error)
    }

    /// 'right' or 'left'.
    #[getter]
    fn side(&self) -> &'static str {
        self.hand.side().as_str()
    }

    /// The model's name.
    #[getter]
    fn name(&self) -> String {
        self.hand.spec().name.clone()
    }

    /// Wrist line to the extended middle fingertip, metres.
    #[getter]
    fn hand_length(&self) -> f64 {
        self.hand.spec().hand_length()
    }

    /// Total mass, kilograms.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.hand.multibody().total_mass()
    }

    /// The 20 joint names in joint-vector (URDF file) order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.hand.joint_names()
    }

    /// Every link name, palm first.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.hand.link_names()
    }

    /// 20×2 array of (lower, upper) joint limits, radians.
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let l = self.hand.joint_limits();
        Array2::from_shape_fn((l.len(), 2), |(r, c)| if c == 0 { l[r].0 } else { l[r].1 }).into_pyarray(py)
    }

    /// Segment lengths by link name, metres.
    #[getter]
    fn segment_lengths(&self) -> Vec<(String, f64)> {
        self.hand
            .spec()
            .fingers
            .iter()
            .flat_map(|f| f.finger.segment_names().into_iter().zip(f.segments).map(move |(n, s)| (format!("{}_{n}", f.finger.name()), s.length)))
            .collect()
    }

    /// Palm box (length, width, thickness), metres.
    #[getter]
    fn palm_size(&self) -> (f64, f64, f64) {
        let p = self.hand.spec().palm;
        (p.length, p.width, p.thickness)
    }

    /// Pose of every link in the palm frame: dict link name → 4×4 homogeneous matrix.
    fn forward_kinematics<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let q = float_array(q, &[FINGER_DOF], "q")?;
        let poses = self.hand.forward_kinematics(&q).map_err(value_error)?;
        let out = PyDict::new(py);
        for (name, pose) in poses {
            out.set_item(name, matrix4(py, pose.to_matrix()))?;
        }
        Ok(out)
    }

    /// 6×20 Jacobian of a link origin, rows [linear; angular], palm axes (LOCAL_WORLD_ALIGNED).
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, link: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = float_array(q, &[FINGER_DOF], "q")?;
        let j = self.hand.jacobian(&q, link).map_err(value_error)?;
        Ok(Array2::from_shape_fn((6, FINGER_DOF), |(r, c)| j[(r, c)]).into_pyarray(py))
    }

    /// 5×3 fingertip positions in the palm frame (thumb, index, middle, ring, little), metres.
    fn fingertip_positions<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = float_array(q, &[FINGER_DOF], "q")?;
        let tips = self.hand.fingertip_positions(&q).map_err(value_error)?;
        Ok(Array2::from_shape_fn((5, 3), |(r, c)| tips[r][c]).into_pyarray(py))
    }

    /// Joint angles bringing the fingertips to 5×3 targets (palm frame, metres), within joint
    /// limits. With `couplings=True` the thesis's coupled finger posture is kept (Eq. III-55).
    /// With `return_info=True` returns `(q, {"errors": 5 distances in m, "converged": bool})`.
    #[pyo3(signature = (fingertip_targets, q0 = None, couplings = false, tolerance = 1e-9, return_info = false))]
    fn inverse_kinematics<'py>(
        &self,
        py: Python<'py>,
        fingertip_targets: &Bound<'py, PyAny>,
        q0: Option<&Bound<'py, PyAny>>,
        couplings: bool,
        tolerance: f64,
        return_info: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let t = float_array(fingertip_targets, &[5, 3], "fingertip_targets")?;
        let targets: [Vector3<f64>; 5] = std::array::from_fn(|i| Vector3::new(t[3 * i], t[3 * i + 1], t[3 * i + 2]));
        let q0 = match q0 {
            Some(q) => float_array(q, &[FINGER_DOF], "q0")?,
            None => self.hand.joint_limits().iter().map(|(lo, hi)| 0.5 * (lo + hi)).collect(),
        };
        let r = self.hand.inverse_kinematics(&targets, &q0, couplings, tolerance).map_err(value_error)?;
        let q = Array1::from(r.q).into_pyarray(py);
        if !return_info {
            return Ok(q.into_any());
        }
        let info = PyDict::new(py);
        info.set_item("errors", PyArray1::from_slice(py, &r.errors))?;
        info.set_item("converged", r.converged)?;
        Ok((q, info).into_pyobject(py)?.into_any())
    }

    /// Completes a 20-vector whose `mask` entries are False by the biomechanical couplings
    /// (Eq. I-2…I-7), and clamps every joint to its limits.
    fn apply_couplings<'py>(&self, py: Python<'py>, q_partial: &Bound<'py, PyAny>, mask: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = float_array(q_partial, &[FINGER_DOF], "q_partial")?;
        let m = float_array(mask, &[FINGER_DOF], "mask")?;
        let measured: Vec<bool> = m.iter().map(|v| *v != 0.0).collect();
        let out = self.hand.apply_couplings(&q, &measured).map_err(value_error)?;
        Ok(Array1::from(out).into_pyarray(py))
    }

    /// 20×20 joint-space mass matrix with the palm fixed (CRBA), kg·m².
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = float_array(q, &[FINGER_DOF], "q")?;
        let m = self.hand.mass_matrix(&q).map_err(value_error)?;
        Ok(Array2::from_shape_fn((FINGER_DOF, FINGER_DOF), |(r, c)| m[(r, c)]).into_pyarray(py))
    }

    /// Bias torques C(q, v) v + g(q) with the palm fixed (RNEA at zero acceleration); gravity in
    /// the palm frame, m/s².
    #[pyo3(signature = (q, v, gravity = (0.0, 0.0, -9.81)))]
    fn bias_forces<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, gravity: (f64, f64, f64)) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = float_array(q, &[FINGER_DOF], "q")?;
        let v = float_array(v, &[FINGER_DOF], "v")?;
        let b = self.hand.bias_forces(&q, &v, &Vector3::new(gravity.0, gravity.1, gravity.2)).map_err(value_error)?;
        Ok(Array1::from(b.as_slice().to_vec()).into_pyarray(py))
    }

    /// Joint accelerations under torques `tau` with the palm fixed; gravity in the palm frame
    /// (Pinocchio's default for the exported URDF); no joint damping or limits.
    #[pyo3(signature = (q, v, tau, gravity = (0.0, 0.0, -9.81)))]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        gravity: (f64, f64, f64),
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = float_array(q, &[FINGER_DOF], "q")?;
        let v = float_array(v, &[FINGER_DOF], "v")?;
        let tau = float_array(tau, &[FINGER_DOF], "tau")?;
        let a = self.hand.forward_dynamics(&q, &v, &tau, &Vector3::new(gravity.0, gravity.1, gravity.2)).map_err(value_error)?;
        Ok(Array1::from(a.as_slice().to_vec()).into_pyarray(py))
    }

    /// 26×26 mass matrix with a free-floating palm (palm twist (linear; angular) in the palm
    /// frame first, then joints: Pinocchio's free-flyer layout).
    fn mass_matrix_floating<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = float_array(q, &[FINGER_DOF], "q")?;
        let m = self.hand.mass_matrix_floating(&q).map_err(value_error)?;
        Ok(Array2::from_shape_fn((26, 26), |(r, c)| m[(r, c)]).into_pyarray(py))
    }

    /// Bias forces (26,) with a free-floating palm at `palm_pose` (4×4); `v` (26,); gravity in
    /// the world frame.
    #[pyo3(signature = (palm_pose, q, v, gravity = (0.0, 0.0, -9.81)))]
    fn bias_forces_floating<'py>(
        &self,
        py: Python<'py>,
        palm_pose: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        gravity: (f64, f64, f64),
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let pose = pose_from(palm_pose, "palm_pose")?;
        let q = float_array(q, &[FINGER_DOF], "q")?;
        let v = float_array(v, &[26], "v")?;
        let b = self.hand.bias_forces_floating(&pose, &q, &v, &Vector3::new(gravity.0, gravity.1, gravity.2)).map_err(value_error)?;
        Ok(Array1::from(b.as_slice().to_vec()).into_pyarray(py))
    }

    /// The soft pads: list of dicts with name, link, mesh (prehensa.fem.TetMesh in the link
    /// frame), fixed (nodes fixed to the bone), young (Pa), poisson, formulation.
    fn pads<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let fem = py.import("prehensa.fem")?;
        let wrapper = fem.getattr("TetMesh")?;
        self.hand
            .pads()
            .map_err(value_error)?
            .into_iter()
            .map(|p| {
                let d = PyDict::new(py);
                d.set_item("name", &p.name)?;
                d.set_item("link", &p.link)?;
                d.set_item("mesh", wrapper.call1((Py::new(py, PyTetMesh { mesh: p.mesh })?,))?)?;
                d.set_item("fixed", PyArray1::from_vec(py, p.fixed.iter().map(|v| *v as i64).collect()))?;
                d.set_item("young", p.material.young)?;
                d.set_item("poisson", p.material.poisson)?;
                d.set_item(
                    "formulation",
                    match p.formulation {
                        Formulation::P1 => "p1",
                        Formulation::AverageNodalPressure => "anp",
                    },
                )?;
                Ok(d)
            })
            .collect()
    }

    /// The hand as a URDF document (palm is the root link; inertias included).
    fn to_urdf(&self) -> String {
        to_urdf(self.hand.multibody())
    }

    /// The virtual-coupling gains the simulation designs for this hand at `timestep` (Table III.4
    /// rule, ω0 = ωe/20), times the scales: joint_stiffness (20,) N·m/rad, joint_damping (20,)
    /// N·m·s/rad, palm_translation_stiffness and palm_orientation_stiffness (3×3), palm_damping
    /// (6×6, (linear; angular)); the simulation adds 5 % of joint_damping as joint friction.
    #[pyo3(signature = (timestep = 1e-3, gain_scale = 1.0, damping_scale = None))]
    fn coupling_gains<'py>(&self, py: Python<'py>, timestep: f64, gain_scale: f64, damping_scale: Option<f64>) -> PyResult<Bound<'py, PyDict>> {
        if !(1e-4..=1e-2).contains(&timestep) || !(gain_scale > 0.0) || damping_scale.is_some_and(|d| !(d > 0.0)) {
            return Err(value_error("timestep in [1e-4, 1e-2] s, positive scales"));
        }
        let g = prehensa_hand::controllers::CouplingGains::design(&self.hand, timestep, 1.0).scaled(gain_scale, damping_scale.unwrap_or(gain_scale));
        let out = PyDict::new(py);
        out.set_item("joint_stiffness", PyArray1::from_slice(py, &g.joint_stiffness))?;
        out.set_item("joint_damping", PyArray1::from_slice(py, &g.joint_damping))?;
        let m3 = |m: &nalgebra::Matrix3<f64>| -> Vec<Vec<f64>> { (0..3).map(|r| (0..3).map(|c| m[(r, c)]).collect()).collect() };
        out.set_item("palm_translation_stiffness", PyArray2::from_vec2(py, &m3(&g.palm.k_translation))?)?;
        out.set_item("palm_orientation_stiffness", PyArray2::from_vec2(py, &m3(&g.palm.k_orientation))?)?;
        let d: Vec<Vec<f64>> = (0..6).map(|r| (0..6).map(|c| g.palm.damping[(r, c)]).collect()).collect();
        out.set_item("palm_damping", PyArray2::from_vec2(py, &d)?)?;
        Ok(out)
    }

    /// The hand as an MJCF document (body and joint names equal the URDF's).
    fn to_mjcf(&self) -> String {
        to_mjcf(self.hand.multibody())
    }

    /// The hand's specification as a model file (the described side).
    fn to_toml(&self) -> String {
        write_hand_spec(self.hand.spec())
    }

    fn __repr__(&self) -> String {
        format!("Hand(name={:?}, side={:?}, hand_length={:.4} m)", self.hand.spec().name, self.hand.side().as_str(), self.hand.spec().hand_length())
    }
}

fn pose_from(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Pose> {
    let m = float_array(obj, &[4, 4], what)?;
    let pose = Pose::from_matrix(&Matrix4::from_row_slice(&m));
    let r = pose.rotation;
    if (r.transpose() * r - nalgebra::Matrix3::identity()).norm() > 1e-6 || (r.determinant() - 1.0).abs() > 1e-6 {
        return Err(value_error(format!("{what}: the rotation block is not orthonormal with determinant +1")));
    }
    Ok(pose)
}

fn twist_from(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<Vector6<f64>>> {
    obj.map(|o| float_array(o, &[6], what).map(|v| Vector6::from_column_slice(&v))).transpose()
}

/// What to simulate: hands, free rigid bodies, the time step and gravity.
#[pyclass(name = "Scene", module = "prehensa")]
struct PyScene {
    scene: Scene,
}

#[pymethods]
impl PyScene {
    /// An empty scene: 1 ms step, gravity (0, 0, −9.81) m/s².
    #[new]
    /// `max_speed` (m/s, rad/s) is the runaway threshold above which a step is rolled back.
    #[pyo3(signature = (timestep = 1e-3, gravity = (0.0, 0.0, -9.81), max_speed = 1e4))]
    fn new(timestep: f64, gravity: (f64, f64, f64), max_speed: f64) -> PyResult<Self> {
        if !(1e-4..=1e-2).contains(&timestep) {
            return Err(value_error(format!("timestep: expected 1e-4 … 1e-2 s, got {timestep}")));
        }
        if !(max_speed > 0.0) {
            return Err(value_error(format!("max_speed: expected a positive speed, got {max_speed}")));
        }
        Ok(Self { scene: Scene { timestep, gravity: Vector3::new(gravity.0, gravity.1, gravity.2), max_speed, ..Scene::new() } })
    }

    /// Reads a scene file (TOML); raises ValueError naming every problem.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Scene::load(&path).map(|scene| Self { scene }).map_err(value_error)
    }

    /// Time step, seconds.
    #[getter]
    fn timestep(&self) -> f64 {
        self.scene.timestep
    }

    /// Names of the hands.
    #[getter]
    fn hand_names(&self) -> Vec<String> {
        self.scene.hands.iter().map(|h| h.name.clone()).collect()
    }

    /// Names of the bodies.
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.scene.bodies.iter().map(|b| b.name.clone()).collect()
    }

    /// Adds a hand driven by `control` ('joint-pd', 'joint-pid', 'fingertip-pd'), its coupling
    /// stiffness scaled by `gain_scale` and damping by `damping_scale` (default: `gain_scale`)
    /// from the Table III.4 design, the palm starting at `palm_pose` (4×4, world); `pads=False`
    /// leaves out the soft pads (only bone capsules and the palm box touch things);
    /// `self_collision=True` makes the hand's non-adjacent bones collide with each other.
    #[pyo3(signature = (hand, name, control = "joint-pd", gain_scale = 1.0, damping_scale = None, palm_pose = None, pads = true, self_collision = false))]
    #[allow(clippy::too_many_arguments)]
    fn add_hand(
        &mut self,
        hand: &PyHand,
        name: &str,
        control: &str,
        gain_scale: f64,
        damping_scale: Option<f64>,
        palm_pose: Option<&Bound<'_, PyAny>>,
        pads: bool,
        self_collision: bool,
    ) -> PyResult<()> {
        let control =
            FingerControl::parse(control).ok_or_else(|| value_error(format!("control: expected joint-pd, joint-pid or fingertip-pd, got '{control}'")))?;
        let damping_scale = damping_scale.unwrap_or(gain_scale);
        if !(gain_scale > 0.0 && damping_scale > 0.0) {
            return Err(value_error("gain_scale and damping_scale must be positive"));
        }
        if self.scene.hands.iter().any(|h| h.name == name) || self.scene.bodies.iter().any(|b| b.name == name) {
            return Err(value_error(format!("name '{name}' is already used in the scene")));
        }
        let pose = palm_pose.map(|p| pose_from(p, "palm_pose")).transpose()?.unwrap_or_default();
        self.scene.add_hand(name, hand.hand.clone(), control, gain_scale, damping_scale, pose);
        let added = self.scene.hands.last_mut().expect("just added");
        added.pads = pads;
        added.self_collision = self_collision;
        Ok(())
    }

    /// Adds a fixed shape: `shape` 'plane' (the floor z ≤ 0 of `pose`), 'box' (full `size`, m),
    /// 'sphere' (`radius`), 'cylinder' or 'capsule' (`radius`, `length`, along the frame's x),
    /// 'mesh' (a closed mesh from `file` (.obj/.stl, times `scale` to metres) or from `vertices`
    /// (n×3, m) and `triangles` (m×3, outward)), 'prism' (`profile`, k×2 [y, z] m, extruded along
    /// x over `length`), at `pose` (4×4, world), surface `material`.
    #[pyo3(signature = (name, shape = "plane", size = None, radius = None, length = None, pose = None, material = "steel", file = None, scale = 1.0, vertices = None, triangles = None, profile = None))]
    #[allow(clippy::too_many_arguments)]
    fn add_fixed(
        &mut self,
        name: &str,
        shape: &str,
        size: Option<(f64, f64, f64)>,
        radius: Option<f64>,
        length: Option<f64>,
        pose: Option<&Bound<'_, PyAny>>,
        material: &str,
        file: Option<std::path::PathBuf>,
        scale: f64,
        vertices: Option<PyReadonlyArray2<'_, f64>>,
        triangles: Option<PyReadonlyArray2<'_, i64>>,
        profile: Option<PyReadonlyArray2<'_, f64>>,
    ) -> PyResult<()> {
        let mesh = mesh_argument(name, shape, file, scale, vertices, triangles, profile, length)?;
        let shape = match (shape, size, radius, length) {
            ("mesh" | "prism", None, None, _) if mesh.is_some() => Shape::Mesh(mesh.expect("checked")),
            ("plane", None, None, None) => Shape::HalfSpace,
            ("box", Some((x, y, z)), None, None) if x > 0.0 && y > 0.0 && z > 0.0 => Shape::Box { half_extents: Vector3::new(x, y, z) * 0.5 },
            ("sphere", None, Some(r), None) if r > 0.0 => Shape::Sphere { radius: r },
            ("cylinder", None, Some(r), Some(l)) if r > 0.0 && l > 0.0 => Shape::Cylinder { radius: r, half_length: 0.5 * l },
            ("capsule", None, Some(r), Some(l)) if r > 0.0 && l > 0.0 => Shape::Capsule { radius: r, half_length: 0.5 * l },
            _ => return Err(value_error("shape: 'plane' takes no size, 'box' a positive size=(x, y, z), 'sphere' a positive radius, 'cylinder' and 'capsule' a positive radius and length, 'mesh' a file or vertices and triangles, 'prism' a profile and length")),
        };
        if self.scene.hands.iter().any(|h| h.name == name)
            || self.scene.bodies.iter().any(|b| b.name == name)
            || self.scene.fixed.iter().any(|f| f.name == name)
        {
            return Err(value_error(format!("name '{name}' is already used in the scene")));
        }
        let pose = pose.map(|p| pose_from(p, "pose")).transpose()?.unwrap_or_default();
        self.scene.add_fixed(SceneFixed { name: name.into(), shape, pose, material: material.into() });
        Ok(())
    }

    /// Sets the friction between two surface materials (`dynamic` defaults to `static`).
    #[pyo3(signature = (a, b, static_mu, dynamic_mu = None))]
    fn set_friction(&mut self, a: &str, b: &str, static_mu: f64, dynamic_mu: Option<f64>) -> PyResult<()> {
        self.scene.friction.set(a, b, FrictionCoefficients { static_mu, dynamic_mu: dynamic_mu.unwrap_or(static_mu) }).map_err(value_error)
    }

    /// Adds a free rigid body: `shape` 'box' (full `size`, m), 'sphere' (`radius`, m), 'cylinder'
    /// (`radius`, `length` along x), 'mesh' or 'prism' (as in `add_fixed`; uniform density, the
    /// body frame the mesh's), `mass` kg, at `pose` (4×4); `device=True` drives it by a 6-DOF
    /// device through the 6D coupling with the Virtuose 6D's limits (35 N, 3.1 N·m); `material`
    /// names its surface in the friction table.
    #[pyo3(signature = (name, shape = "box", size = None, radius = None, mass = 1.0, pose = None, device = false, material = "steel", length = None, file = None, scale = 1.0, vertices = None, triangles = None, profile = None))]
    #[allow(clippy::too_many_arguments)]
    fn add_body(
        &mut self,
        name: &str,
        shape: &str,
        size: Option<(f64, f64, f64)>,
        radius: Option<f64>,
        mass: f64,
        pose: Option<&Bound<'_, PyAny>>,
        device: bool,
        material: &str,
        length: Option<f64>,
        file: Option<std::path::PathBuf>,
        scale: f64,
        vertices: Option<PyReadonlyArray2<'_, f64>>,
        triangles: Option<PyReadonlyArray2<'_, i64>>,
        profile: Option<PyReadonlyArray2<'_, f64>>,
    ) -> PyResult<()> {
        let mesh = mesh_argument(name, shape, file, scale, vertices, triangles, profile, length)?;
        let shape = match (shape, size, radius, length) {
            ("mesh" | "prism", None, None, _) if mesh.is_some() => BodyShape::Mesh(mesh.expect("checked")),
            ("box", Some((x, y, z)), None, None) if x > 0.0 && y > 0.0 && z > 0.0 => BodyShape::Box(Vector3::new(x, y, z)),
            ("sphere", None, Some(r), None) if r > 0.0 => BodyShape::Sphere(r),
            ("cylinder", None, Some(r), Some(l)) if r > 0.0 && l > 0.0 => BodyShape::Cylinder(r, l),
            _ => return Err(value_error("shape: 'box' takes a positive size=(x, y, z), 'sphere' a positive radius, 'cylinder' a positive radius and length (along x), 'mesh' a file or vertices and triangles, 'prism' a profile and length")),
        };
        if !(mass > 0.0) {
            return Err(value_error(format!("mass: expected a positive mass in kg, got {mass}")));
        }
        if self.scene.hands.iter().any(|h| h.name == name) || self.scene.bodies.iter().any(|b| b.name == name) {
            return Err(value_error(format!("name '{name}' is already used in the scene")));
        }
        let pose = pose.map(|p| pose_from(p, "pose")).transpose()?.unwrap_or_default();
        let inertia = shape_inertia(&shape, mass);
        let device = device.then(|| DeviceCoupling::virtuose(mass, inertia.inertia.trace() / 3.0, self.scene.timestep));
        self.scene.add_body(SceneBody { name: name.into(), shape, mass, pose, device, material: material.into() });
        Ok(())
    }
}

/// The mesh of a 'mesh' or 'prism' shape argument (None for other shapes).
#[allow(clippy::too_many_arguments)]
fn mesh_argument(
    name: &str,
    shape: &str,
    file: Option<std::path::PathBuf>,
    scale: f64,
    vertices: Option<PyReadonlyArray2<'_, f64>>,
    triangles: Option<PyReadonlyArray2<'_, i64>>,
    profile: Option<PyReadonlyArray2<'_, f64>>,
    length: Option<f64>,
) -> PyResult<Option<MeshShape>> {
    use prehensa_sim::collision::mesh_io::load_mesh;
    let made = match (shape, file, vertices, triangles, profile, length) {
        ("mesh", Some(f), None, None, None, None) => load_mesh(&f, scale),
        ("mesh", None, Some(v), Some(t), None, None) => {
            let (v, t) = (v.as_array(), t.as_array());
            if v.ncols() != 3 || t.ncols() != 3 {
                return Err(value_error(format!("vertices: expected n×3 and triangles m×3, got {}×{} and {}×{}", v.nrows(), v.ncols(), t.nrows(), t.ncols())));
            }
            let tris: Option<Vec<[usize; 3]>> =
                t.rows().into_iter().map(|r| (r.iter().all(|&i| i >= 0)).then(|| [r[0] as usize, r[1] as usize, r[2] as usize])).collect();
            let tris = tris.ok_or_else(|| value_error("triangles: expected non-negative vertex indices"))?;
            MeshShape::new(name, v.rows().into_iter().map(|r| Vector3::new(r[0], r[1], r[2])).collect(), tris)
        }
        ("prism", None, None, None, Some(p), Some(l)) => {
            let p = p.as_array();
            if p.ncols() != 2 {
                return Err(value_error(format!("profile: expected k×2 [y, z] points, got {}×{}", p.nrows(), p.ncols())));
            }
            MeshShape::prism(name, &p.rows().into_iter().map(|r| [r[0], r[1]]).collect::<Vec<_>>(), l)
        }
        ("mesh", ..) => return Err(value_error("shape 'mesh': expected file=... or vertices=... with triangles=...")),
        ("prism", ..) => return Err(value_error("shape 'prism': expected profile=... (k×2) and length=...")),
        _ => return Ok(None),
    };
    made.map(Some).map_err(value_error)
}

/// What one step did.
#[pyclass(name = "StepReport", module = "prehensa", frozen, get_all)]
struct PyStepReport {
    /// Time at the end of the step, s.
    time: f64,
    /// Wall-clock seconds per stage.
    stages: Vec<(String, f64)>,
    /// Joint-limit constraints active.
    active_limits: usize,
    /// Gauss–Seidel sweeps of the contact and limit solve.
    solver_sweeps: usize,
    /// Largest residual of the contact law or a limit after the solve, m/s (rad/s).
    solver_residual: f64,
    /// Whether the solve reached its tolerance within its sweep cap.
    solver_converged: bool,
    /// (articulation, reason) of every rolled-back step over the call.
    fallbacks: Vec<(String, String)>,
    /// Contacts of the last step: (body a, body b, point (3,), normal b→a (3,), gap m, normal
    /// force N, friction force along the two tangents (2,) N, "open" | "stick" | "slip"), bodies
    /// named "articulation/body".
    contacts: Vec<(String, String, [f64; 3], [f64; 3], f64, f64, [f64; 2], &'static str)>,
    /// Per pad of the last step: (name, normal force N, friction force N, contacts, slipping).
    pad_forces: Vec<(String, f64, f64, usize, usize)>,
    /// Per finger (and palm) of the last step: (name, normal N, friction N, contacts, slipping).
    finger_forces: Vec<(String, f64, f64, usize, usize)>,
}

#[pymethods]
impl PyStepReport {
    fn __repr__(&self) -> String {
        format!("StepReport(time={:.6}, active_limits={}, fallbacks={:?})", self.time, self.active_limits, self.fallbacks)
    }
}

/// A running simulation of a scene.
#[pyclass(name = "Simulation", module = "prehensa")]
struct PySimulation {
    sim: Simulation,
}

#[pymethods]
impl PySimulation {
    /// Builds the simulation of a scene, everything at rest at its initial pose.
    #[new]
    fn new(scene: &PyScene) -> PyResult<Self> {
        Simulation::new(&scene.scene).map(|sim| Self { sim }).map_err(value_error)
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Sets the measured hand: `palm_pose` 4×4 (world), `palm_twist` (6,) `(linear; angular)` in
    /// the palm frame, `joints` (20,) glove angles in radians, `fingertips` 5×3 in the palm frame.
    /// Arguments left out keep their previous value.
    #[pyo3(signature = (name, palm_pose = None, joints = None, fingertips = None, palm_twist = None))]
    fn set_hand_target(
        &mut self,
        name: &str,
        palm_pose: Option<&Bound<'_, PyAny>>,
        joints: Option<&Bound<'_, PyAny>>,
        fingertips: Option<&Bound<'_, PyAny>>,
        palm_twist: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let pose = palm_pose.map(|p| pose_from(p, "palm_pose")).transpose()?;
        let twist = twist_from(palm_twist, "palm_twist")?;
        let joints = joints.map(|q| float_array(q, &[FINGER_DOF], "joints")).transpose()?;
        let tips = fingertips
            .map(|f| float_array(f, &[5, 3], "fingertips").map(|t| std::array::from_fn(|i| Vector3::new(t[3 * i], t[3 * i + 1], t[3 * i + 2]))))
            .transpose()?;
        self.sim.set_hand_target(name, pose, twist, joints.as_deref(), tips).map_err(value_error)
    }

    /// Puts a hand's joints at `joints` (20,) radians, at rest, and makes them its target (a
    /// starting posture: nothing is simulated in between).
    fn place_hand(&mut self, name: &str, joints: &Bound<'_, PyAny>) -> PyResult<()> {
        let q = float_array(joints, &[FINGER_DOF], "joints")?;
        self.sim.place_hand(name, &q).map_err(value_error)
    }

    /// Sets the pose (4×4, world) and twist (6,) of a body's device.
    #[pyo3(signature = (name, pose, twist = None))]
    fn set_device_pose(&mut self, name: &str, pose: &Bound<'_, PyAny>, twist: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let pose = pose_from(pose, "pose")?;
        let twist = twist_from(twist, "twist")?.unwrap_or_else(Vector6::zeros);
        self.sim.set_device_pose(name, pose, twist).map_err(value_error)
    }

    /// Advances `n` steps; returns the last step's report with every rollback of the `n` steps.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, n: usize) -> PyStepReport {
        let mut fallbacks = Vec::new();
        let mut r = StepReport::default();
        for _ in 0..n.max(1) {
            self.sim.step_into(&mut r);
            fallbacks.extend(r.fallbacks.iter().map(|f| (f.articulation.clone(), f.reason.to_string())));
        }
        let model = self.sim.model();
        let name = |(a, b): (usize, usize)| format!("{}/{}", model.articulations[a].name, model.articulations[a].body.bodies()[b].name);
        let contacts = r
            .contacts
            .iter()
            .map(|c| {
                let status = match c.status {
                    ContactStatus::Open => "open",
                    ContactStatus::Stick => "stick",
                    ContactStatus::Slip => "slip",
                };
                (
                    name(c.a),
                    name(c.b),
                    [c.point[0], c.point[1], c.point[2]],
                    [c.normal[0], c.normal[1], c.normal[2]],
                    c.gap,
                    c.force,
                    [c.friction[0], c.friction[1]],
                    status,
                )
            })
            .collect();
        let sums = |v: Vec<ForceSum>| v.into_iter().map(|f| (f.name, f.normal, f.tangential, f.contacts, f.slipping)).collect();
        PyStepReport {
            pad_forces: sums(pad_forces(model, &r)),
            finger_forces: sums(finger_forces(model, &r)),
            contacts,
            time: r.time,
            stages: r.stages.iter().map(|(n, t)| (n.to_string(), *t)).collect(),
            active_limits: r.active_limits,
            solver_sweeps: r.solver.sweeps,
            solver_residual: r.solver.residual,
            solver_converged: r.solver.converged,
            fallbacks,
        }
    }

    /// A hand's state: `palm_pose` 4×4, `q` (20,), `v` (26,) = palm twist (linear; angular, palm
    /// frame) then joint rates.
    fn hand_state<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
        let st = self.sim.hand_state(name).map_err(value_error)?;
        let out = PyDict::new(py);
        out.set_item("palm_pose", matrix4(py, st.palm_pose.to_matrix()))?;
        out.set_item("q", PyArray1::from_slice(py, &st.q))?;
        out.set_item("v", PyArray1::from_slice(py, &st.v))?;
        Ok(out)
    }

    /// A body's state: `pose` 4×4 and `twist` (6,) (linear; angular, body frame).
    fn body_state<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
        let (pose, twist) = self.sim.body_state(name).map_err(value_error)?;
        let out = PyDict::new(py);
        out.set_item("pose", matrix4(py, pose.to_matrix()))?;
        out.set_item("twist", PyArray1::from_slice(py, twist.as_slice()))?;
        Ok(out)
    }

    /// The contacts the collision stage finds at the current state (what the next step sees;
    /// `margin`, `max_per_pair` override the scene's settings), as a numpy structured array with
    /// fields body_a, body_b (U96: 'articulation/geometry' or 'articulation/pad'), pad, node
    /// (int64: side a's pad and its mesh node, −1 for a rigid shape), point (3,), normal (3,)
    /// (from b towards a), gap (m), id (U96, stable across steps while the contact lasts).
    #[pyo3(signature = (margin = None, max_per_pair = None))]
    fn contacts<'py>(&mut self, py: Python<'py>, margin: Option<f64>, max_per_pair: Option<usize>) -> PyResult<Bound<'py, PyAny>> {
        let mut options = self.sim.model().options.contact.clone();
        if let Some(m) = margin {
            if !(m.is_finite() && m >= 0.0) {
                return Err(value_error(format!("margin: expected a non-negative distance in m, got {m}")));
            }
            options.margin = m;
        }
        if let Some(k) = max_per_pair {
            options.max_per_pair = k;
        }
        let contacts = self.sim.contacts(Some(&options));
        let np = py.import("numpy")?;
        let dtype = np.call_method1(
            "dtype",
            (vec![
                ("body_a", "U96"),
                ("body_b", "U96"),
                ("pad", "i8"),
                ("node", "i8"),
                ("point", "(3,)f8"),
                ("normal", "(3,)f8"),
                ("gap", "f8"),
                ("id", "U96"),
            ],),
        )?;
        let rows: Vec<(String, String, i64, i64, [f64; 3], [f64; 3], f64, String)> = contacts
            .iter()
            .map(|n| {
                let c = &n.contact;
                let (pad, node) = c.pad.map_or((-1, -1), |(p, k)| (p as i64, k as i64));
                (
                    n.a.clone(),
                    n.b.clone(),
                    pad,
                    node,
                    [c.point[0], c.point[1], c.point[2]],
                    [c.normal[0], c.normal[1], c.normal[2]],
                    c.gap,
                    format!("{:?}", c.key),
                )
            })
            .collect();
        np.call_method1("array", (rows, dtype))
    }

    /// The wrench the body's device renders, (force; moment) world frame, clamped to its limits,
    /// and whether it was clamped.
    fn device_wrench<'py>(&self, py: Python<'py>, name: &str) -> PyResult<(Bound<'py, PyArray1<f64>>, bool)> {
        let (w, saturated) = self.sim.device_wrench(name).map_err(value_error)?;
        Ok((PyArray1::from_slice(py, w.as_slice()), saturated))
    }
}

/// Table III.4: rows (ω0, k, b, 2√(km)) over ω0 = ωe/20 … ωe/10, from a period (s) or ωe (rad/s).
#[pyfunction]
#[pyo3(signature = (period = None, mass = 1.0, xi = 1.0, sampling_pulsation = None))]
fn gain_table<'py>(py: Python<'py>, period: Option<f64>, mass: f64, xi: f64, sampling_pulsation: Option<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let omega_e = match (period, sampling_pulsation) {
        (Some(t), None) if t > 0.0 => 2.0 * std::f64::consts::PI / t,
        (None, Some(w)) if w > 0.0 => w,
        _ => return Err(value_error("give a positive period (s) or sampling_pulsation (rad/s), not both")),
    };
    let rows = gains::gain_table(omega_e, mass, xi);
    Ok(Array2::from_shape_fn((rows.len(), 4), |(r, c)| [rows[r].omega0, rows[r].stiffness, rows[r].damping, rows[r].critical_damping][c]).into_pyarray(py))
}

/// Stability of m ẍ + b ẋ + k x = 0 under `scheme` ('explicit', 'central', 'implicit') with step
/// `period`: dict with continuous_stable, overshoot_free, damping_ratio, discrete_stable, poles
/// (2 complex), spectral_radius, characteristic.
#[pyfunction]
#[pyo3(signature = (mass, stiffness, damping, period, scheme = "implicit"))]
fn stability<'py>(py: Python<'py>, mass: f64, stiffness: f64, damping: f64, period: f64, scheme: &str) -> PyResult<Bound<'py, PyDict>> {
    let scheme_kind = gains::Scheme::parse(scheme).ok_or_else(|| value_error(format!("scheme: expected explicit, central or implicit, got '{scheme}'")))?;
    if !(mass > 0.0 && stiffness > 0.0 && damping >= 0.0 && period > 0.0) {
        return Err(value_error("mass, stiffness and period must be positive, damping non-negative"));
    }
    let r = gains::analyse(mass, stiffness, damping, period, scheme_kind);
    let out = PyDict::new(py);
    out.set_item("continuous_stable", r.continuous_stable)?;
    out.set_item("overshoot_free", r.overshoot_free)?;
    out.set_item("damping_ratio", r.damping_ratio)?;
    out.set_item("discrete_stable", r.discrete_stable)?;
    let poles: Vec<Bound<'py, PyComplex>> = r.poles.iter().map(|p| PyComplex::from_doubles(py, p.re, p.im)).collect();
    out.set_item("poles", poles)?;
    out.set_item("spectral_radius", r.spectral_radius)?;
    out.set_item("characteristic", r.characteristic.to_vec())?;
    Ok(out)
}

fn fem_error(e: impl std::fmt::Display) -> PyErr {
    value_error(e)
}

fn parse_formulation(f: &str) -> PyResult<Formulation> {
    match f {
        "p1" => Ok(Formulation::P1),
        "anp" => Ok(Formulation::AverageNodalPressure),
        other => Err(value_error(format!("formulation: expected 'p1' (plain constant-strain tetrahedra) or 'anp' (average nodal pressure), got '{other}'"))),
    }
}

fn index_list(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<usize>> {
    let np = obj.py().import("numpy")?;
    let arr = np.call_method1("asarray", (obj,))?;
    let raw: Vec<i64> = arr.call_method1("astype", ("int64",))?.call_method0("ravel")?.call_method0("tolist")?.extract()?;
    raw.into_iter()
        .map(|v| if v >= 0 && (v as usize) < n { Ok(v as usize) } else { Err(value_error(format!("{what}: node {v} is outside 0…{}", n.saturating_sub(1)))) })
        .collect()
}

/// A linear tetrahedral mesh (metres). Build with `sphere`, `ellipsoid`, `box`, `cylindrical_shell`
/// or `load`.
#[pyclass(name = "TetMesh", module = "prehensa.fem", frozen)]
struct PyTetMesh {
    mesh: TetMesh,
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
    fn stiffness_csc<'py>(
        &self,
        py: Python<'py>,
        young: f64,
        poisson: f64,
        formulation: &str,
    ) -> PyResult<(Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<f64>>)> {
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
    ) -> PyResult<(Bound<'py, PyArray1<i64>>, Bound<'py, PyArray2<f64>>)> {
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

fn curve_dict<'py>(py: Python<'py>, curve: &[IndentationPoint]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("depth", PyArray1::from_vec(py, curve.iter().map(|p| p.depth).collect()))?;
    d.set_item("force", PyArray1::from_vec(py, curve.iter().map(|p| p.force).collect()))?;
    d.set_item("contact_area", PyArray1::from_vec(py, curve.iter().map(|p| p.contact_area).collect()))?;
    d.set_item("contact_nodes", PyArray1::from_vec(py, curve.iter().map(|p| p.contact_nodes as i64).collect()))?;
    d.set_item("residual", PyArray1::from_vec(py, curve.iter().map(|p| p.residual).collect()))?;
    Ok(d)
}

/// A rigid plate or ball pressed down onto the top of a mesh whose base is held, frictionless,
/// quasi-static: dict of depth (m), force (N), contact_area (m²), contact_nodes, residual.
#[pyfunction]
#[pyo3(signature = (mesh, young, poisson, indenter = "plate", radius = None, depths = None, formulation = "p1"))]
fn indent<'py>(
    py: Python<'py>,
    mesh: &PyTetMesh,
    young: f64,
    poisson: f64,
    indenter: &str,
    radius: Option<f64>,
    depths: Option<&Bound<'py, PyAny>>,
    formulation: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let material = Material::new(young, poisson).map_err(fem_error)?;
    let shape = match (indenter, radius) {
        ("plate", None) => IndenterShape::Plate,
        ("sphere", Some(r)) => IndenterShape::Sphere(r),
        _ => return Err(value_error("indenter: 'plate' (no radius) or 'sphere' with a radius in m")),
    };
    let depths = match depths {
        Some(d) => {
            let n: usize = d.py().import("numpy")?.call_method1("size", (d,))?.extract()?;
            float_array(d, &[n], "depths")?
        }
        None => return Err(value_error("depths: give the indentation depths in m")),
    };
    let curve = fem_indent(&mesh.mesh, &material, parse_formulation(formulation)?, shape, &depths).map_err(fem_error)?;
    curve_dict(py, &curve)
}

/// The thesis's elastic sphere pressed onto a rigid plane (Fig. IV.109): dict of depth, force,
/// contact_area, contact_nodes, residual, plus weight (N), weight_depth (m or None), nodes, tets.
/// `nodes` (with `seed`) meshes an unstructured ball instead of the structured one.
#[pyfunction]
#[pyo3(signature = (radius = 0.01, resolution = 6, young = 1e7, poisson = 0.49, formulation = "anp", density = 1100.0, depths = None, nodes = None, seed = 0))]
#[allow(clippy::too_many_arguments)]
fn sphere_on_plane<'py>(
    py: Python<'py>,
    radius: f64,
    resolution: usize,
    young: f64,
    poisson: f64,
    formulation: &str,
    density: f64,
    depths: Option<&Bound<'py, PyAny>>,
    nodes: Option<usize>,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let material = Material::new(young, poisson).map_err(fem_error)?;
    let depths = match depths {
        Some(d) => {
            let n: usize = d.py().import("numpy")?.call_method1("size", (d,))?.extract()?;
            float_array(d, &[n], "depths")?
        }
        None => (0..=10).map(|k| k as f64 * 0.05 * radius / 10.0).collect(),
    };
    let ball = match nodes {
        Some(nodes) => BallMesh::Unstructured { nodes, seed },
        None => BallMesh::Structured(resolution),
    };
    let r = fem_sphere_on_plane(radius, ball, &material, parse_formulation(formulation)?, density, &depths).map_err(fem_error)?;
    let d = curve_dict(py, &r.curve)?;
    d.set_item("weight", r.weight)?;
    d.set_item("weight_depth", r.weight_depth)?;
    d.set_item("nodes", r.nodes)?;
    d.set_item("tets", r.tets)?;
    Ok(d)
}

/// A rigid flat plate pressed onto a hand's pad from the palmar side (tilted by `plate_angle`
/// radians towards the fingertip): dict of depth, force, contact_area, contact_nodes, residual.
#[pyfunction]
#[pyo3(signature = (hand, finger, pad, depths, plate_angle = 0.0))]
fn pad_compression<'py>(py: Python<'py>, hand: &PyHand, finger: &str, pad: &str, depths: &Bound<'py, PyAny>, plate_angle: f64) -> PyResult<Bound<'py, PyDict>> {
    let finger = Finger::parse(finger).ok_or_else(|| value_error(format!("finger: expected thumb, index, middle, ring or little, got '{finger}'")))?;
    let n: usize = py.import("numpy")?.call_method1("size", (depths,))?.extract()?;
    let depths = float_array(depths, &[n], "depths")?;
    let curve = hand_pad_compression(&hand.hand, finger, pad, &depths, plate_angle).map_err(value_error)?;
    curve_dict(py, &curve)
}

/// Fits a pad's Young's modulus to measured `depths` (m) and `forces` (N) of a flat plate pressed
/// on it: dict with young (Pa), predicted_force (N), rms_log_error, max_relative_error.
#[pyfunction]
#[pyo3(signature = (hand, finger, pad, depths, forces, plate_angle = 0.0))]
fn calibrate_pad<'py>(
    py: Python<'py>,
    hand: &PyHand,
    finger: &str,
    pad: &str,
    depths: &Bound<'py, PyAny>,
    forces: &Bound<'py, PyAny>,
    plate_angle: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let finger = Finger::parse(finger).ok_or_else(|| value_error(format!("finger: expected thumb, index, middle, ring or little, got '{finger}'")))?;
    let n: usize = py.import("numpy")?.call_method1("size", (depths,))?.extract()?;
    let depths = float_array(depths, &[n], "depths")?;
    let forces = float_array(forces, &[n], "forces")?;
    let fit = prehensa_hand::pads::calibrate_pad(&hand.hand, finger, pad, &depths, &forces, plate_angle).map_err(value_error)?;
    let out = PyDict::new(py);
    out.set_item("young", fit.young)?;
    out.set_item("predicted_force", PyArray1::from_slice(py, &fit.predicted))?;
    out.set_item("rms_log_error", fit.rms_log_error)?;
    out.set_item("max_relative_error", fit.max_relative_error)?;
    Ok(out)
}

/// The given hand, or the default right hand.
fn hand_or_default(hand: Option<&PyHand>) -> std::borrow::Cow<'_, Hand> {
    match hand {
        Some(h) => std::borrow::Cow::Borrowed(&h.hand),
        None => std::borrow::Cow::Owned(Hand::default_hand(Side::Right)),
    }
}

/// A block released at rest on a plane tilted by `angle` radians: dict with sliding, acceleration
/// (fitted, m/s² down the slope), expected_acceleration (closed form), displacement (m),
/// max_penetration (m), converged, time and position (arrays).
#[pyfunction]
#[pyo3(signature = (angle, mu, mass = 1.0, duration = 1.0, mu_dynamic = None, timestep = 1e-3))]
fn incline<'py>(py: Python<'py>, angle: f64, mu: f64, mass: f64, duration: f64, mu_dynamic: Option<f64>, timestep: f64) -> PyResult<Bound<'py, PyDict>> {
    let friction = FrictionCoefficients { static_mu: mu, dynamic_mu: mu_dynamic.unwrap_or(mu) };
    let r = Incline { angle, friction, mass, duration, timestep }.run().map_err(value_error)?;
    let out = PyDict::new(py);
    out.set_item("sliding", r.sliding)?;
    out.set_item("acceleration", r.acceleration)?;
    out.set_item("expected_acceleration", r.expected_acceleration)?;
    out.set_item("displacement", r.displacement)?;
    out.set_item("max_penetration", r.max_penetration)?;
    out.set_item("converged", r.converged)?;
    out.set_item("time", PyArray1::from_slice(py, &r.time))?;
    out.set_item("position", PyArray1::from_slice(py, &r.position))?;
    Ok(out)
}

/// Two index pulps of `hand` (the default right hand if None) squeeze an upright cylinder of
/// `mass` kg with `grip_force` N each: dict with held, slip (m), final_speed (m/s), threshold_mu,
/// mean_contacts, unconverged_steps, time and slip_history (arrays).
#[pyfunction]
#[pyo3(signature = (mu, grip_force, mass, duration = 2.0, hand = None))]
fn pinch<'py>(py: Python<'py>, mu: f64, grip_force: f64, mass: f64, duration: f64, hand: Option<&PyHand>) -> PyResult<Bound<'py, PyDict>> {
    let hand = hand_or_default(hand);
    let r = Pinch { mu, grip_force, mass, duration, ..Default::default() }.run(&hand).map_err(value_error)?;
    let out = PyDict::new(py);
    out.set_item("held", r.held)?;
    out.set_item("slip", r.slip)?;
    out.set_item("final_speed", r.final_speed)?;
    out.set_item("threshold_mu", r.threshold_mu)?;
    out.set_item("mean_contacts", r.mean_contacts)?;
    out.set_item("unconverged_steps", r.unconverged_steps)?;
    out.set_item("time", PyArray1::from_slice(py, &r.time))?;
    out.set_item("slip_history", PyArray1::from_slice(py, &r.slip_history))?;
    Ok(out)
}

/// The padded hand (`hand`, default right) closes on a cylinder of `mass` kg, lifts it, holds it
/// `duration` s and opens: dict with held, drift (m), max_penetration (m), mean_contacts,
/// dropped, drop (m), unconverged_steps, median_step_s, grip_force (N), force_jitter (N).
#[pyfunction]
#[pyo3(signature = (mass = 0.3, mu = None, duration = 10.0, hand = None, pads = true))]
fn power_grasp<'py>(py: Python<'py>, mass: f64, mu: Option<f64>, duration: f64, hand: Option<&PyHand>, pads: bool) -> PyResult<Bound<'py, PyDict>> {
    let hand = hand_or_default(hand);
    let r = PowerGrasp { mass, mu: mu.map(|m| (m, m)), duration, pads, ..Default::default() }.run(&hand).map_err(value_error)?;
    let out = PyDict::new(py);
    out.set_item("held", r.held)?;
    out.set_item("drift", r.drift)?;
    out.set_item("max_penetration", r.max_penetration)?;
    out.set_item("mean_contacts", r.mean_contacts)?;
    out.set_item("dropped", r.dropped)?;
    out.set_item("drop", r.drop)?;
    out.set_item("unconverged_steps", r.unconverged_steps)?;
    out.set_item("median_step_s", r.median_step_s)?;
    out.set_item("grip_force", r.grip_force)?;
    out.set_item("force_jitter", r.force_jitter)?;
    Ok(out)
}

/// One finger of `hand` (default right) closes to 95 % of its flexion limits until its pads press
/// on each other: dict with pad_contacts, pad_force (N), contacts_at_rest, angles and targets
/// ((3,) MCP, PIP, DIP, rad), max_deformation (m), unconverged_steps, fallbacks.
#[pyfunction]
#[pyo3(signature = (finger = "index", duration = 1.0, hand = None))]
fn finger_flexion<'py>(py: Python<'py>, finger: &str, duration: f64, hand: Option<&PyHand>) -> PyResult<Bound<'py, PyDict>> {
    let f = Finger::parse(finger).ok_or_else(|| value_error(format!("finger: expected index, middle, ring or little, got '{finger}'")))?;
    let hand = hand_or_default(hand);
    let r = hand_finger_flexion(&hand, f, duration).map_err(value_error)?;
    let out = PyDict::new(py);
    out.set_item("pad_contacts", r.pad_contacts)?;
    out.set_item("pad_force", r.pad_force)?;
    out.set_item("contacts_at_rest", r.contacts_at_rest)?;
    out.set_item("angles", PyArray1::from_slice(py, &r.angles))?;
    out.set_item("targets", PyArray1::from_slice(py, &r.targets))?;
    out.set_item("max_deformation", r.max_deformation)?;
    out.set_item("unconverged_steps", r.unconverged_steps)?;
    out.set_item("fallbacks", r.fallbacks)?;
    Ok(out)
}

/// Native core of the `prehensa` package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyHand>()?;
    m.add_class::<PyScene>()?;
    m.add_class::<PySimulation>()?;
    m.add_class::<PyStepReport>()?;
    m.add_class::<PyTetMesh>()?;
    m.add_function(wrap_pyfunction!(gain_table, m)?)?;
    m.add_function(wrap_pyfunction!(stability, m)?)?;
    m.add_function(wrap_pyfunction!(indent, m)?)?;
    m.add_function(wrap_pyfunction!(sphere_on_plane, m)?)?;
    m.add_function(wrap_pyfunction!(pad_compression, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_pad, m)?)?;
    m.add_function(wrap_pyfunction!(incline, m)?)?;
    m.add_function(wrap_pyfunction!(pinch, m)?)?;
    m.add_function(wrap_pyfunction!(power_grasp, m)?)?;
    m.add_function(wrap_pyfunction!(finger_flexion, m)?)?;
    Ok(())
}
