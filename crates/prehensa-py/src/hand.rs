//! `prehensa.Hand`: building a hand, its kinematics, dynamics and exports.

use crate::convert::{float_array, matrix4, parse_side, pose_from, value_error};
use crate::fem::PyTetMesh;
use nalgebra::Vector3;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use prehensa_hand::anatomy::FINGER_DOF;
use prehensa_hand::model_file::write_hand_spec;
use prehensa_hand::{Hand, Sex};
use prehensa_sim::export::{to_mjcf, to_urdf};
use prehensa_sim::fem::Formulation;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A human hand: 20 finger joints on a palm, kinematics in the palm frame (metres, radians).
#[pyclass(name = "Hand", module = "prehensa", frozen)]
pub(crate) struct PyHand {
    pub(crate) hand: Hand,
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
