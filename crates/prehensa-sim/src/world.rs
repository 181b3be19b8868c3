//! The simulated world: an immutable `Model` (what is simulated) and a mutable `State` (where it
//! is now). Many states may share one model.

use nalgebra::{DMatrix, DVector, Vector3, Vector6};

use crate::collision::narrow::PadSurface;
use crate::collision::rigid::ParryShape;
use crate::collision::trimesh::{DistanceGrid, TriMesh};
use crate::dynamics::Base;
use crate::fem::{SurfaceCompliance, TetMesh};
use crate::friction::FrictionTable;
use crate::multibody::MultiBody;
use crate::se3::Pose;
use crate::step::StepWorkspace;

/// One articulated tree in the world (a hand, a tool, a free object).
#[derive(Clone, Debug)]
pub struct ArticulationModel {
    /// Name, unique in the world.
    pub name: String,
    /// The tree.
    pub body: MultiBody,
    /// Whether its root floats (6 DOF) or is welded to the world.
    pub base: Base,
    /// Viscous damping of each joint, N·m·s/rad (treated implicitly).
    pub joint_damping: Vec<f64>,
}

impl ArticulationModel {
    /// Degrees of freedom, base included.
    pub fn nv(&self) -> usize {
        self.base.dof() + self.body.dof()
    }
}

/// Settings of the step.
#[derive(Clone, Debug, PartialEq)]
pub struct StepOptions {
    /// Time step, seconds (0.1 ms to 10 ms).
    pub timestep: f64,
    /// Gravity in the world frame, m/s².
    pub gravity: Vector3<f64>,
    /// Any generalised speed above this (m/s or rad/s) counts as a runaway and is rolled back.
    pub max_speed: f64,
    /// Contact detection and the constraint solve.
    pub contact: ContactOptions,
}

impl Default for StepOptions {
    fn default() -> Self {
        Self { timestep: 1e-3, gravity: Vector3::new(0.0, 0.0, -9.81), max_speed: 1e4, contact: ContactOptions::default() }
    }
}

/// Settings of contact detection and of the Gauss–Seidel solve of contacts and joint limits.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactOptions {
    /// Contacts are created this far before the surfaces touch, m (no popping).
    pub margin: f64,
    /// Fraction of an existing penetration pushed out per step.
    pub penetration_correction: f64,
    /// Gauss–Seidel sweeps an island gets at most before it is solved directly (fewer when the
    /// residual's rate of decrease says they will not reach the tolerance).
    pub gs_sweeps: usize,
    /// Gauss–Seidel sweeps of an island too large for the direct solve; stopped here it is
    /// reported unconverged.
    pub max_sweeps: usize,
    /// The solve stops when every contact's and limit's residual is below this, m/s (rad/s).
    pub tolerance: f64,
    /// The largest working set the direct solve takes, in rows (three per contact, one per
    /// limit): its LU costs `O(rows³)`.
    pub direct_rows: usize,
    /// Newton iterations per round of the direct solve.
    pub newton_iterations: usize,
    /// ADMM iterations per round of the direct solve, when Newton's line search stalls.
    pub admm_iterations: usize,
    /// Above this many contacts for one pad–shape pair, the deepest per cell are kept.
    pub max_per_pair: usize,
    /// Cell of that reduction, m.
    pub reduction_cell: f64,
    /// Proximal weight of the local solves, relative to each contact's mean Delassus diagonal:
    /// a contact's impulse moves towards its local solution only as far as the term
    /// `ρ ‖P − P_previous‖²` lets it. The converged solution is unchanged (the term vanishes
    /// there); Gauss–Seidel converges much faster on hyperstatic contact sets (many hard contacts
    /// squeezing one light object), where plain sweeps stall.
    pub proximal: f64,
    /// Whether pads on different bodies are tested against each other (the pads of a flexing
    /// finger pressing on each other; the costliest part of detection).
    pub pad_pad: bool,
}

impl Default for ContactOptions {
    fn default() -> Self {
        Self {
            margin: 1e-3,
            penetration_correction: 0.2,
            gs_sweeps: 40,
            max_sweeps: 200,
            tolerance: 1e-6,
            direct_rows: 600,
            newton_iterations: 24,
            admm_iterations: 100,
            max_per_pair: 32,
            reduction_cell: 3e-3,
            proximal: 0.2,
            pad_pad: true,
        }
    }
}

/// Cell of a pad skin's distance grid, m.
const SKIN_GRID_CELL: f64 = 1.5e-3;

/// A deformable pad fixed on one body: its surface nodes at rest in the body frame and the
/// condensed compliance of its free surface nodes (the deformation lives in the body frame, so
/// body motion never strains it).
#[derive(Clone, Debug)]
pub struct PadModel {
    /// Name, unique among pads.
    pub name: String,
    /// Articulation carrying it.
    pub articulation: usize,
    /// Body carrying it.
    pub body: usize,
    /// Surface material (friction table key).
    pub material: String,
    /// Boundary nodes of the mesh (mesh indices, ascending).
    pub surface_nodes: Vec<usize>,
    /// Rest position of each boundary node in the body frame, m.
    pub rest: Vec<Vector3<f64>>,
    /// For each boundary node, its index among the compliance's nodes (`None`: fixed to the body).
    pub free_index: Vec<Option<usize>>,
    /// `3m × 3m` compliance of the free boundary nodes in the body frame, m/N.
    pub compliance: DMatrix<f64>,
    /// Stiffness-proportional damping time `α`, s: the pad obeys `K (δ + α δ̇) = f` (Kelvin–Voigt;
    /// 0 is the thesis's purely quasi-static pad, which lets a body bounce and rock on it).
    pub damping_time: f64,
    /// The skin at rest in the body frame (boundary triangles over the surface nodes, in their
    /// order): what other pads' nodes touch.
    pub skin: TriMesh,
    /// Sampled distance to the skin at rest, body frame: culls far nodes before the exact search.
    pub skin_grid: DistanceGrid,
}

impl PadModel {
    /// A pad from its mesh (in the body frame) and the mesh's surface compliance.
    pub fn new(name: &str, articulation: usize, body: usize, material: &str, mesh: &TetMesh, compliance: &SurfaceCompliance) -> PadModel {
        let surface_nodes = mesh.boundary_nodes();
        let rest: Vec<Vector3<f64>> = surface_nodes.iter().map(|&v| mesh.nodes()[v]).collect();
        let free_index = surface_nodes.iter().map(|v| compliance.nodes.binary_search(v).ok()).collect();
        let index_of = |v: usize| surface_nodes.binary_search(&v).expect("boundary faces use boundary nodes");
        let triangles = mesh.boundary_faces().iter().map(|f| f.map(index_of)).collect();
        let skin = TriMesh::new(rest.clone(), triangles);
        let skin_grid = DistanceGrid::new(&skin, SKIN_GRID_CELL, SKIN_GRID_CELL);
        PadModel {
            name: name.into(),
            articulation,
            body,
            material: material.into(),
            surface_nodes,
            rest,
            free_index,
            compliance: compliance.matrix.clone(),
            damping_time: 0.0,
            skin,
            skin_grid,
        }
    }

    /// The 3 × 3 compliance block between two free nodes (indices into the compliance), m/N.
    pub fn block(&self, i: usize, j: usize) -> nalgebra::Matrix3<f64> {
        self.compliance.fixed_view::<3, 3>(3 * i, 3 * j).into_owned()
    }
}

/// Why a model cannot be simulated.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ModelError {
    /// Time step outside the supported range.
    #[error("timestep {0} s is outside the supported 1e-4 … 1e-2 s")]
    Timestep(f64),
    /// A damping vector of the wrong length or with negative entries.
    #[error("articulation '{0}': joint_damping must have one non-negative value per joint")]
    Damping(String),
    /// Two articulations with one name.
    #[error("articulation name '{0}' is used twice")]
    DuplicateName(String),
    /// A pad that does not fit its model.
    #[error("pad '{0}': {1}")]
    Pad(String, String),
    /// Contact settings out of range.
    #[error("contact options: {0}")]
    Contact(String),
    /// A reshaped articulation whose tree differs from the one it replaces.
    #[error("articulation '{0}' cannot be reshaped: {1}")]
    Reshape(String, String),
}

/// Everything that is simulated, fixed while stepping.
#[derive(Clone, Debug)]
pub struct Model {
    /// The articulations, in a fixed order; not to be changed after [`Model::new`], which builds
    /// their collision shapes.
    pub articulations: Vec<ArticulationModel>,
    /// Step settings.
    pub options: StepOptions,
    /// Deformable pads on the articulations' bodies.
    pub pads: Vec<PadModel>,
    /// Friction coefficients by surface material pair.
    pub friction: FrictionTable,
    /// Per articulation, the body pairs whose rigid shapes are tested against each other (empty:
    /// no self-collision, the default); see [`Model::set_self_collision`].
    pub self_pairs: Vec<std::collections::BTreeSet<(usize, usize)>>,
    /// Per articulation, the largest normal force one of its contacts can carry, N (infinite,
    /// the default: rigid). Above it the body gives way (a finger crushed, a part breaking): the
    /// contact carries its limit and lets the bodies close; see [`Model::set_contact_force_limit`].
    pub contact_force_limits: Vec<f64>,
    /// Per articulation, the normal stiffness of its surfaces' contacts, N/m (infinite, the
    /// default: rigid); see [`Model::set_contact_stiffness`].
    pub contact_stiffnesses: Vec<f64>,
    /// The joints that bend elastically, then yield (`hinge.rs`); see [`Model::add_plastic_hinge`].
    pub plastic_hinges: Vec<crate::hinge::PlasticHinge>,
    /// Every rigid geometry of the articulations, in order (bodies in order, then their
    /// geometries), with its parry shape built once here and placed by pose each step.
    pub(crate) geometries: Vec<GeometrySlot>,
}

/// Sets `articulation`'s entry of a per-articulation contact setting to `value` (positive),
/// naming the setting and what it expects when refused.
fn set_positive(values: &mut [f64], articulation: usize, value: f64, setting: &str, expected: &str) -> Result<(), ModelError> {
    if !(value > 0.0) {
        return Err(ModelError::Contact(format!("{setting}: expected {expected}, got {value}")));
    }
    let slot = values.get_mut(articulation).ok_or_else(|| ModelError::Contact(format!("{setting}: articulation {articulation} does not exist")))?;
    *slot = value;
    Ok(())
}

/// Where one rigid geometry of the model is, and its shape converted for parry.
#[derive(Clone, Debug)]
pub(crate) struct GeometrySlot {
    pub articulation: usize,
    pub body: usize,
    /// Index among the body's geometries.
    pub in_body: usize,
    /// Index among the articulation's geometries (contact keys use it).
    pub in_articulation: usize,
    pub parry: ParryShape,
}

impl Model {
    /// Turns the self-collision of an articulation's rigid shapes on or off: on, every pair of
    /// its bodies that carry shapes is tested except a body with its parent and with its
    /// grandparent across a massless connector (they share a joint); pads keep their own
    /// pad–pad test.
    pub fn set_self_collision(&mut self, articulation: usize, on: bool) -> Result<(), ModelError> {
        let art =
            self.articulations.get(articulation).ok_or_else(|| ModelError::Contact(format!("self-collision: articulation {articulation} does not exist")))?;
        let bodies = art.body.bodies();
        let adjacent = crate::collision::broad::adjacent_pairs(&art.body);
        self.self_pairs[articulation] = if on {
            (0..bodies.len())
                .flat_map(|i| (i + 1..bodies.len()).map(move |j| (i, j)))
                .filter(|&(i, j)| !bodies[i].geometries.is_empty() && !bodies[j].geometries.is_empty() && !adjacent.contains(&(i, j)))
                .collect()
        } else {
            Default::default()
        };
        Ok(())
    }

    /// Sets the largest normal force one contact on `articulation` carries, N (positive; infinite
    /// for rigid). A body squeezed between two driven bodies — a finger under a press's ram —
    /// has no force that keeps it out of both: with a limit, its contacts carry that force and
    /// the bodies close through it, where without one the solve's impulses grow without bound.
    pub fn set_contact_force_limit(&mut self, articulation: usize, newtons: f64) -> Result<(), ModelError> {
        set_positive(&mut self.contact_force_limits, articulation, newtons, "contact force limit", "a positive force in N")
    }

    /// Sets the stiffness of each rigid contact on `articulation`, N/m (positive; infinite for
    /// rigid): the contact's normal and tangential rows get the compliance `β / (k h²)` (β the
    /// penetration correction), so that at rest it carries `F = k δ` at an overlap `δ`. Real
    /// surfaces give by micrometres under load; a few such contacts along one line (a sheet on a
    /// die's shoulder) then share the load by their overlaps instead of in any of the infinitely
    /// many ways a rigid, hyperstatic set allows — whose singular `W` is what stalls a solve.
    /// Two sides with stiffnesses act in series.
    pub fn set_contact_stiffness(&mut self, articulation: usize, newtons_per_metre: f64) -> Result<(), ModelError> {
        set_positive(&mut self.contact_stiffnesses, articulation, newtons_per_metre, "contact stiffness", "a positive stiffness in N/m")
    }

    /// Makes a revolute joint an elastic–plastic hinge (`hinge.rs`): its drive, if any, should be
    /// off (the hinge is its own spring). Returns the hinge's index (its state's in
    /// [`State::hinges`]).
    pub fn add_plastic_hinge(&mut self, hinge: crate::hinge::PlasticHinge) -> Result<usize, ModelError> {
        let err = |what: String| ModelError::Contact(format!("plastic hinge: {what}"));
        let art = self.articulations.get(hinge.articulation).ok_or_else(|| err(format!("articulation {} does not exist", hinge.articulation)))?;
        if hinge.joint >= art.body.dof() {
            return Err(err(format!("'{}' has {} joints, not a joint {}", art.name, art.body.dof(), hinge.joint)));
        }
        if self.plastic_hinges.iter().any(|h| (h.articulation, h.joint) == (hinge.articulation, hinge.joint)) {
            return Err(err(format!("joint {} of '{}' is a hinge already", hinge.joint, art.name)));
        }
        hinge.law.check().map_err(err)?;
        self.plastic_hinges.push(hinge);
        Ok(self.plastic_hinges.len() - 1)
    }

    /// Checks and assembles a model.
    pub fn new(articulations: Vec<ArticulationModel>, options: StepOptions) -> Result<Model, ModelError> {
        if !(1e-4..=1e-2).contains(&options.timestep) {
            return Err(ModelError::Timestep(options.timestep));
        }
        for (i, a) in articulations.iter().enumerate() {
            if a.joint_damping.len() != a.body.dof() || a.joint_damping.iter().any(|d| !(*d >= 0.0)) {
                return Err(ModelError::Damping(a.name.clone()));
            }
            if articulations[..i].iter().any(|b| b.name == a.name) {
                return Err(ModelError::DuplicateName(a.name.clone()));
            }
        }
        let c = &options.contact;
        // Written as what is accepted, so that a NaN anywhere is refused.
        let acceptable = c.margin >= 0.0
            && c.margin.is_finite()
            && (0.0..=1.0).contains(&c.penetration_correction)
            && c.max_sweeps > 0
            && c.tolerance > 0.0
            && c.reduction_cell > 0.0
            && c.proximal >= 0.0
            && c.proximal.is_finite();
        if !acceptable {
            return Err(ModelError::Contact(format!(
                "expected margin ≥ 0, penetration_correction in [0, 1], max_sweeps ≥ 1, tolerance > 0, reduction_cell > 0 and a finite proximal ≥ 0, got {c:?}"
            )));
        }
        let self_pairs = vec![Default::default(); articulations.len()];
        let mut geometries = Vec::new();
        for (a, art) in articulations.iter().enumerate() {
            let mut in_articulation = 0;
            for (b, body) in art.body.bodies().iter().enumerate() {
                for (in_body, g) in body.geometries.iter().enumerate() {
                    geometries.push(GeometrySlot { articulation: a, body: b, in_body, in_articulation, parry: ParryShape::new(&g.shape) });
                    in_articulation += 1;
                }
            }
        }
        let contact_force_limits = vec![f64::INFINITY; articulations.len()];
        let contact_stiffnesses = vec![f64::INFINITY; articulations.len()];
        Ok(Model {
            articulations,
            options,
            pads: Vec::new(),
            friction: FrictionTable::standard(),
            self_pairs,
            contact_force_limits,
            contact_stiffnesses,
            plastic_hinges: Vec::new(),
            geometries,
        })
    }

    /// Gives articulation `a` new dimensions while it is being simulated: `body` must be the
    /// same tree — its bodies, parents, joints (kinds, axes and limits) and each body's shapes of
    /// the same kinds and names — with other lengths, placements, inertias or shape sizes (a
    /// sheet whose bend line moves to where the punch meets it). Its collision shapes are rebuilt;
    /// its state (joint angles and rates) and the contacts' keys carry over unchanged.
    pub fn reshape_articulation(&mut self, a: usize, body: MultiBody) -> Result<(), ModelError> {
        let old = &self.articulations.get(a).ok_or_else(|| ModelError::Reshape(format!("#{a}"), "no such articulation".into()))?.body;
        let refuse = |why: String| ModelError::Reshape(old.name().to_string(), why);
        if body.bodies().len() != old.bodies().len() {
            return Err(refuse(format!("{} bodies, expected {}", body.bodies().len(), old.bodies().len())));
        }
        for (new, was) in body.bodies().iter().zip(old.bodies()) {
            let same_joint = new.joint.kind == was.joint.kind && new.joint.name == was.joint.name;
            let same_shapes = new.geometries.len() == was.geometries.len()
                && new
                    .geometries
                    .iter()
                    .zip(&was.geometries)
                    .all(|(g, h)| g.name == h.name && std::mem::discriminant(&g.shape) == std::mem::discriminant(&h.shape));
            if new.name != was.name || new.parent != was.parent || !same_joint || !same_shapes {
                return Err(refuse(format!("body '{}' differs in its name, parent, joint or shapes", new.name)));
            }
            let mass = new.inertia.mass;
            if !(mass.is_finite() && mass >= 0.0 && (mass > 0.0) == (was.inertia.mass > 0.0)) {
                return Err(refuse(format!("body '{}': mass {}", new.name, new.inertia.mass)));
            }
        }
        for slot in self.geometries.iter_mut().filter(|g| g.articulation == a) {
            slot.parry = ParryShape::new(&body.bodies()[slot.body].geometries[slot.in_body].shape);
        }
        self.articulations[a].body = body;
        Ok(())
    }

    /// Adds a pad, checking it against the articulations.
    pub fn add_pad(&mut self, pad: PadModel) -> Result<usize, ModelError> {
        let err = |what: String| ModelError::Pad(pad.name.clone(), what);
        let Some(art) = self.articulations.get(pad.articulation) else {
            return Err(err(format!("articulation {} does not exist", pad.articulation)));
        };
        if pad.body >= art.body.bodies().len() {
            return Err(err(format!("body {} does not exist in '{}'", pad.body, art.name)));
        }
        let free = pad.free_index.iter().flatten().count();
        if pad.rest.len() != pad.surface_nodes.len() || pad.free_index.len() != pad.surface_nodes.len() {
            return Err(err("one rest position and one free index per surface node expected".into()));
        }
        if pad.compliance.nrows() != 3 * free || pad.compliance.ncols() != 3 * free {
            return Err(err(format!(
                "compliance is {}×{}, expected {}×{} for {free} free surface nodes",
                pad.compliance.nrows(),
                pad.compliance.ncols(),
                3 * free,
                3 * free
            )));
        }
        if !(pad.damping_time >= 0.0 && pad.damping_time.is_finite()) {
            return Err(err(format!("damping_time must be a finite time ≥ 0 s, got {}", pad.damping_time)));
        }
        if !pad.compliance.iter().all(|x| x.is_finite()) || !pad.rest.iter().all(|p| p.iter().all(|x| x.is_finite())) {
            return Err(err("non-finite compliance or rest position".into()));
        }
        if self.pads.iter().any(|p| p.name == pad.name) {
            return Err(err("the name is used twice".into()));
        }
        self.pads.push(pad);
        Ok(self.pads.len() - 1)
    }

    /// Index of an articulation by name.
    pub fn articulation(&self, name: &str) -> Option<usize> {
        self.articulations.iter().position(|a| a.name == name)
    }

    /// The geometry of a slot.
    pub(crate) fn geometry(&self, slot: &GeometrySlot) -> &crate::multibody::Geometry {
        &self.articulations[slot.articulation].body.bodies()[slot.body].geometries[slot.in_body]
    }
}

/// Where one articulation is: root pose, joint angles and generalised velocity.
#[derive(Debug, PartialEq)]
pub struct ArticulationState {
    /// Root pose in the world (identity for a fixed base).
    pub base_pose: Pose,
    /// Joint angles, radians.
    pub q: Vec<f64>,
    /// Generalised velocity: root twist `(linear; angular)` in the root frame (free base), then joint rates.
    pub v: DVector<f64>,
    /// For an articulation without degrees of freedom, moved by the caller (a press ram, a back
    /// gauge): the world velocity `(linear velocity of the root origin; angular velocity)` of its
    /// root this step, m/s and rad/s. Contacts feel it as a known velocity of an infinitely
    /// massive body; zero for a fixed one. Unused when the articulation has degrees of freedom.
    pub kinematic_twist: Vector6<f64>,
}

impl Clone for ArticulationState {
    fn clone(&self) -> Self {
        ArticulationState { base_pose: self.base_pose, q: self.q.clone(), v: self.v.clone(), kinematic_twist: self.kinematic_twist }
    }

    /// Copies into the existing buffers (the step keeps its last good state this way, without
    /// allocating).
    fn clone_from(&mut self, source: &Self) {
        self.base_pose = source.base_pose;
        self.kinematic_twist = source.kinematic_twist;
        self.q.clone_from(&source.q);
        if self.v.len() == source.v.len() {
            self.v.copy_from(&source.v);
        } else {
            self.v = source.v.clone();
        }
    }
}

/// Where one pad is: its surface nodes' displacement and their collision tree.
#[derive(Clone, Debug)]
pub struct PadState {
    /// Displacement of each surface node from rest, body frame, m (zero for fixed nodes).
    pub displacement: Vec<Vector3<f64>>,
    /// The deformed surface in the world, refitted every step.
    pub(crate) surface: PadSurface,
}

/// Everything that changes while stepping.
#[derive(Clone, Debug)]
pub struct State {
    /// Simulated time, seconds.
    pub time: f64,
    /// One entry per articulation of the model.
    pub articulations: Vec<ArticulationState>,
    /// One entry per pad of the model.
    pub pads: Vec<PadState>,
    /// The last step's contacts (key, point, impulse in world axes, status), sorted by key: the
    /// next step starts from them (warm start).
    pub(crate) warm_start: Vec<crate::step::WarmContact>,
    /// The joint limits that held at the end of the last step, (articulation, coordinate, +1 for
    /// a lower / −1 for an upper limit, impulse N·m·s): the next step starts from them.
    pub(crate) limit_warm_start: Vec<(usize, usize, f64, f64)>,
    /// Per plastic hinge of the model, its plastic angle, hardening and last moment.
    pub hinges: Vec<crate::hinge::HingeState>,
    /// The state before the last step, restored when a step fails its checks.
    pub(crate) last_good: Vec<ArticulationState>,
    /// Every per-step buffer of the pipeline, sized for the model and reused.
    pub(crate) work: StepWorkspace,
}

impl State {
    /// The rest state of a model: roots at `base_poses`, joints at 0 clamped into their limits.
    pub fn new(model: &Model, base_poses: &[Pose]) -> State {
        let articulations: Vec<ArticulationState> = model
            .articulations
            .iter()
            .enumerate()
            .map(|(i, a)| ArticulationState {
                base_pose: base_poses.get(i).copied().unwrap_or_default(),
                q: a.body.joint_limits().iter().map(|(lo, hi)| 0.0_f64.clamp(*lo, *hi)).collect(),
                v: DVector::zeros(a.nv()),
                kinematic_twist: Vector6::zeros(),
            })
            .collect();
        let pads = model
            .pads
            .iter()
            .enumerate()
            .map(|(i, p)| PadState {
                displacement: vec![Vector3::zeros(); p.rest.len()],
                surface: PadSurface::new(i as u32, p.surface_nodes.clone(), p.rest.clone()),
            })
            .collect();
        let mut state = State {
            time: 0.0,
            last_good: articulations.clone(),
            articulations,
            pads,
            warm_start: Vec::new(),
            limit_warm_start: Vec::new(),
            hinges: Vec::new(),
            work: StepWorkspace::new(model),
        };
        state.settle_hinges(model);
        state
    }

    /// Every plastic hinge at rest where its joint is now (its plastic angle the joint's angle,
    /// no hardening yet): after setting joint angles on a new state.
    pub fn settle_hinges(&mut self, model: &Model) {
        self.hinges.clear();
        self.hinges.extend(
            model
                .plastic_hinges
                .iter()
                .map(|h| crate::hinge::HingeState { plastic_angle: self.articulations[h.articulation].q[h.joint], ..Default::default() }),
        );
    }
}
