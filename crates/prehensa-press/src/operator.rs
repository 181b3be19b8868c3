//! The scripted operator: two padded hands driven through their virtual couplings (the same
//! targets a tracker and glove would give), placing the sheet on the press and keeping clear
//! of — or not — the tools while the ram closes.
//!
//! One bend, as an operator does it: the sheet is carried palms up on both hands' palm and
//! finger pads (fingers straight: flexed fingers yield under a sheet's weight; each thumb, which
//! stands palmar of the palm in every posture of the model, held past the sheet's side edge),
//! under its centre of mass; moved back until its back edge meets the gauge stops; lowered onto
//! the die and the supports; the pedal after a reaction time. A careful operator (carefulness
//! ≥ ½) takes the hands down and away before the punch reaches the sheet; a careless one holds
//! at the die's edge and keeps holding the front flange with one hand, riding up with it as it
//! rises (the sheet follow-up that breaks wrists) and pushed by it, while the other, before the
//! pedal, goes round the sheet's front edge, turns palm down and holds the sheet flat with its
//! straight fingers under the punch line (the hand pitched fingertips down, so that the fingers'
//! pulps and not the thumb — palmar of the palm — lie on it). It leaves (out along the sheet
//! first, then up) when the punch tip comes within `leave_punch_at` of the sheet, or a reaction
//! time after the ram stops or the punch touches it; or it reaches in only a set time after the
//! pedal, while the ram closes. After a protective device's stop the operator resets the machine
//! once the hands are out, and presses the pedal again.
//! Speed scales every motion; the seed draws small grip and timing variations, so the same seed
//! gives a bit-identical trial. The sheet is held only through the contact solve.
//!
//! Several bends: after a stroke the bent part tips onto the die and the front supports by its
//! own weight (its front portion the heavier), the new flange standing at the back. The
//! operator's hands come round in front of it, palms upright on its front edge, and push it back
//! over the die and the supports until that flange's outer face meets the gauge stops (each bend
//! after the first is gauged on the previous flange), then the pedal again. (Carrying it there
//! on the palms, as the first bend does, failed: with the part's weight shared with the die
//! behind the hands, steel dragging on steel beats skin on steel and the part fell short.)
//!
//! After the last bend the hands take the part off the press and lay it across the stacking
//! table in front of the machine (`removal_ways`): palms up with their pads under its centre of
//! mass, which a bent part has near the bend, the fingers turned out about the vertical just as
//! far as keeps the fingertips in front of the die (reaching in straight, the palms lay in front
//! of the centre of mass and the part's weight on the fingertips' light phalanges made each step
//! 5–18 ms).
//!
//! A bend programmed with an end-for-end turn (`Turn::EndForEnd`) has the part turned about the
//! vertical before it, on the stacking table (`turn_ways`): taken off the press as a finished
//! part is and set down on the table; turned a quarter turn twice, each time lifted on the palms
//! under its sides where they overhang the table, turned on them about its centre of mass and set
//! down again, the hands going out and round to its new sides (a half turn in one go would cross
//! the arms); then carried back onto the die and the supports, short of the stops, and pushed to
//! them by its front edge as after any bend.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use prehensa_hand::anatomy::{dof_index, Finger};
use prehensa_hand::simulation::{Simulation, SimulationError};
use prehensa_hand::Hand;
use prehensa_sim::step::StepReport;
use prehensa_sim::Pose;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cycle::{BendingCycle, CyclePhase, OperatorCommand, Turn};
use crate::ram::RamPhase;

/// How the operator behaves.
#[derive(Clone, Debug, PartialEq)]
pub struct OperatorParams {
    /// Multiplies every motion's speed (1: the nominal durations below).
    pub speed: f64,
    /// From "ready" to the pedal, s.
    pub reaction_time: f64,
    /// 1: hands well clear of the tools; 0: hands at the tools.
    pub carefulness: f64,
    /// Seeds the grip and timing variations.
    pub seed: u64,
    /// A careless operator's hand on top of the sheet leaves when the punch tip comes this close
    /// to the sheet, m (0: it stays until the ram stops or touches it).
    pub leave_punch_at: f64,
    /// When a careless operator's other hand sets off round the sheet to hold it under the
    /// punch: `None` before the pedal (it is there when the ram starts), or this long after it,
    /// s (it reaches in while the ram closes).
    pub reach_after_pedal: Option<f64>,
    /// A working two-hand control's actuators (right hand's, left's; world, m): the operator
    /// runs the stroke with both hands on them instead of the pedal.
    pub buttons: Option<[Vector3<f64>; 2]>,
}

/// The name of each hand in the scene.
pub const RIGHT: &str = "right";
pub const LEFT: &str = "left";

/// Nominal durations at speed 1, s.
const CARRY: f64 = 0.8;
const LOWER: f64 = 0.4;
const WITHDRAW: f64 = 0.6;
/// How far in front of the gauge the sheet starts, and how much the carry overshoots the stop
/// (the pulps slide under the sheet once its edge is stopped), m.
const APPROACH: f64 = 0.03;
const OVERSHOOT: f64 = 0.002;
/// How high the sheet is carried above the die, how much the hands rise while settling it to
/// take up their pads' compression under its weight, and how far they sink below it once it is
/// laid down, m.
const TAKE_UP: f64 = 0.004;
const CARRY_HEIGHT: f64 = 0.012;
const SINK: f64 = 0.006;
/// A careless operator's hand on top of the sheet leaves by default when the punch tip comes
/// this close to the sheet, m (a finger is thicker than the 6 mm of the speed-change point).
pub const LEAVE_PUNCH_AT: f64 = 0.05;
/// Each leg of the hand's way round the sheet's front edge, s at speed 1.
const LEG: f64 = 0.2;
/// Each of the three legs from the laid sheet to a two-hand control's actuators, s at speed 1.
const TO_BUTTONS: f64 = 0.3;
/// The legs of that way.
const ON_TOP_LEGS: usize = 5;
/// Each leg of the hands' way round to the part's front edge after a bend, and the push, s at
/// speed 1.
const REGRASP_LEG: f64 = 0.4;
const PUSH: f64 = 0.8;
/// How far in front of the front edge the palms come, and how far past its place at the stops
/// they push (their pads take up the difference), m.
const PALM_GAP: f64 = 0.02;
const PUSH_PAST: f64 = 0.002;
/// A part pushed to the stops is squared against them until its gap at every gauge finger is
/// below this, m, with at most `SQUARINGS` further pushes of `SQUARE` s each at speed 1 (an
/// operator sees a part that meets one stop and stands off the other and pushes that side on).
const SQUARE_TOLERANCE: f64 = 1e-4;
const SQUARINGS: usize = 6;
const SQUARE: f64 = 0.25;
/// How much further than its gap a squaring palm pushes, m, doubled at each further squaring:
/// the palm's pads and coupling turn it into force (about 2 N per millimetre).
const SQUARE_PRESS: f64 = 1e-3;
/// Carrying the finished part from the press to the stacking table, s at speed 1, and how high
/// the pulps are lifted to take it off the die and the supports, m above the shoulder plane
/// (the hands' couplings give under the part's weight: at the first carry's height the palms
/// took two thirds of it, and slid out from under it as they moved off).
const CARRY_AWAY: f64 = 1.2;
const REMOVE_LIFT: f64 = 0.04;
/// The fingertips of palms taking the finished part off keep this far in front of the die, m: a
/// careful operator as far as while the sheet is bent (its nearest fingertip 10 mm from the
/// danger zone), a careless one closer.
const CAREFUL_REMOVAL_CLEARANCE: f64 = 0.02;
const CARELESS_REMOVAL_CLEARANCE: f64 = 0.005;
/// However fast the operator, a part on flat palms is carried no harder than this, m/s²: a third
/// of what skin on steel holds (0.6 g), so that it does not slide off them.
const CARRY_ACCELERATION: f64 = 2.0;
/// The peak acceleration of a minimum-jerk move over a distance d in a time T, in d/T²: 10/√3.
const MINIMUM_JERK_PEAK_ACCELERATION: f64 = 5.773_502_691_896_258;
/// The palms come down to this above the stacking table at the pace of the other lowerings,
/// then set the part down on it over as long again, m.
const SET_DOWN: f64 = 0.01;
/// Having set it down, the palms go on down beside the table to this below its top before they
/// leave forwards, clear of the part's overhang, m.
const BELOW_TABLE: f64 = 0.05;
/// A part carried back from the stacking table after a turn is laid on the die this far in front
/// of the stops, then pushed to them, m.
const SHORT_OF_STOPS: f64 = 0.02;
/// The palms' pads' middles lie this far inside a part's side edges when they lift it to turn it
/// or carry it back, m: each thumb, palmar of the palm, past the edge, as when the part is carried
/// to the gauges (a thumb under the part took its weight and tipped it).
const TURN_GRIP_INSIDE: f64 = 0.04;
/// And at least this far outside the stacking table's edges, m: beside it, and, the part turned a
/// quarter turn on them, in front of and behind it (a palm half a hand's width, 45 mm, and room).
const TURN_GRIP_OUTSIDE: f64 = 0.06;
/// A part set down on the stacking table, or lifted off it, clears the sheet supports' ends and
/// undersides by this, m.
const SUPPORTS_CLEARANCE: f64 = 0.03;
/// Where a part is slid in under the supports' ends on its way down onto the table: this above
/// the table, m.
const SLIDE_ABOVE: f64 = 0.02;
/// A quarter turn of the part on the palms, s at speed 1.
const TURN: f64 = 1.6;

/// Where the operator is in its script.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage {
    /// Settling the sheet on the hands.
    Settle,
    /// Carrying the sheet back to the gauge stops.
    Carry,
    /// Laying it down on the die and supports.
    Lower,
    /// Waiting its reaction time, then pressing the pedal.
    Pedal,
    /// Holding the pedal while the ram makes its stroke.
    Stroke,
    /// Hands going down and away from the sheet.
    Withdraw,
    /// Hands round to the bent part's front edge for the next bend.
    Regrasp,
    /// Palms pushing it back to the gauge stops.
    Push,
    /// Turning the part for the next bend on the stacking table.
    Turn,
    /// Taking the finished part off the press and laying it on the stacking table.
    Remove,
    /// Done with the part.
    Done,
}

/// Whoever works the press in a trial: the hands' targets (and a device's handle) each step,
/// and the commands to the machine.
pub trait Operator {
    /// The operator's two hands.
    fn rigs(&self) -> &[HandRig; 2];
    /// Where each hand starts (palm pose, posture).
    fn initial(&self) -> [(Pose, Vec<f64>); 2];
    /// The sheet's starting pose (its frame: back edge, mid-plane).
    fn sheet_start(&self) -> Pose;
    /// The targets for the coming step and the commands to the machine, knowing the last step's
    /// contacts (what the hands feel).
    fn step(&mut self, t: f64, cycle: &BendingCycle, sim: &mut Simulation, last: &StepReport) -> Result<OperatorCommand, SimulationError>;
    /// What it is doing, for progress lines.
    fn stage_name(&self) -> &'static str;
    /// Whether the hands carry the sheet's weight now.
    fn carrying(&self) -> bool;
    /// Done with the part, hands away.
    fn done(&self) -> bool;
    /// The distance between a force-feedback arm's handle and where it holds the sheet, m
    /// (None without an arm).
    fn handle_stretch(&self, _sim: &Simulation) -> Result<Option<f64>, SimulationError> {
        Ok(None)
    }
}

/// Whether the last step had `a` and `b` (articulations by name) pressing on each other.
pub fn touching(sim: &Simulation, last: &StepReport, a: &str, b: &str) -> bool {
    let model = sim.model();
    let (Some(a), Some(b)) = (model.articulation(a), model.articulation(b)) else { return false };
    last.contacts.iter().any(|c| c.force > 0.0 && ((c.a.0 == a && c.b.0 == b) || (c.a.0 == b && c.b.0 == a)))
}

/// Interpolates two poses (translation linearly, rotation along the shortest arc).
pub fn blend(a: &Pose, b: &Pose, s: f64) -> Pose {
    // The direct conversion: the iterative `from_matrix`, started from the identity, can settle
    // on the wrong rotation for a half turn, and every palm-up pose is one (a half turn about a
    // horizontal axis): between two of them the hand was swung fingers up through the part.
    let qa = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(a.rotation));
    let qb = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(b.rotation));
    let q = qa.slerp(&qb, s);
    Pose::new(*q.to_rotation_matrix().matrix(), a.translation + (b.translation - a.translation) * s)
}

pub use prehensa_hand::trajectories::minimum_jerk;

/// Why a hand's rig cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum RigError {
    #[error(transparent)]
    Hand(#[from] prehensa_hand::HandError),
    #[error("the hand's pads: {0}")]
    Pads(String),
}

/// A hand's rig: its model, postures, and the grip offsets found from its pads.
#[derive(Clone, Debug)]
pub struct HandRig {
    pub name: &'static str,
    pub hand: Hand,
    /// Palm-up support posture: fingers straight (the palm and fingers carry; flexed fingers
    /// yield under a sheet's weight), the thumb as extended as it goes.
    pub support: Vec<f64>,
    /// Pressing a sheet flat with the fingers: palm down, pitched `PRESS_PITCH` fingertips down
    /// so that the straight fingers' pulps, not the thumb (palmar of the palm), lie on it. The
    /// lowest pad point's height below the palm origin and the middle fingertip's offset along
    /// −y (towards the machine), m.
    pressing_depth: f64,
    pressing_reach: f64,
    /// The pulps' highest point above the palm, palm up, m (support posture).
    pulp_above_palm: f64,
    /// The fingertips' reach from the palm origin along the fingers (palm x), m.
    reach: f64,
    /// The lowest point of all its pads below the palm, palm down (thumb included), m.
    palm_down_depth: f64,
    /// How far the palm's own pads stand out of its palmar side, m, and the middle of their
    /// extent along the fingers (palm x), m: where a palm pushes on an edge.
    palm_pad_depth: f64,
    palm_pad_middle: f64,
    /// The fingertips in the support posture, palm frame, m.
    support_tips: [Vector3<f64>; 5],
    /// Lateral position (world x) of the hand, m.
    pub x: f64,
}

/// Fingers along −y (towards the machine), palm up.
fn palm_up() -> Matrix3<f64> {
    Matrix3::new(0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0)
}

/// How far a hand pressing a sheet with its fingers is pitched fingertips down, rad: enough for
/// the straight fingers' pulps to lie lower than the thumb, which stands palmar of the palm.
const PRESS_PITCH: f64 = 0.6;

/// A palm carrying a finished part is turned out about the vertical in steps of this, up to
/// `MAX_YAW`, rad (turned further, the palm's pads lie across the part, the heel's hypothenar
/// pad behind its centre of mass and the thumb in front: the part tipped back onto the die).
const YAW_STEP: f64 = 0.05;
const MAX_YAW: f64 = 1.4;

/// Palm down, fingers along −y pitched `PRESS_PITCH` down.
fn pressing_rotation() -> Matrix3<f64> {
    prehensa_sim::se3::rotation_about_axis(&Vector3::x(), PRESS_PITCH) * prehensa_sim::se3::rotation_about_axis(&Vector3::y(), std::f64::consts::PI) * palm_up()
}

impl HandRig {
    /// The rig of `hand` at world x `x`.
    pub fn new(name: &'static str, hand: Hand, x: f64) -> Result<Self, RigError> {
        let limits = hand.joint_limits();
        let clamp = |q: Vec<f64>| -> Vec<f64> { q.iter().zip(&limits).map(|(v, (lo, hi))| v.clamp(*lo, *hi)).collect() };
        let mut support = vec![0.0; limits.len()];
        for (k, deg) in [0.0_f64, -25.0, 10.0, 0.0].iter().enumerate() {
            support[dof_index(Finger::Thumb, k)] = deg.to_radians();
        }
        let support = clamp(support);
        // The pads that carry: the palm's and the four fingers' (the thumb, palmar of the palm
        // whatever its posture, is held past the sheet's side edge).
        let lowest_pad = |q: &[f64], with_thumb: bool| -> Result<f64, RigError> {
            let links = hand.forward_kinematics(q)?;
            let mut lowest: f64 = 0.0;
            for pad in hand.pads().map_err(|e| RigError::Pads(e.to_string()))?.into_iter().filter(|p| with_thumb || !p.name.starts_with("thumb")) {
                if let Some((_, pose)) = links.iter().find(|(n, _)| *n == pad.link) {
                    lowest = pad.mesh.nodes().iter().map(|p| pose.transform_point(p)[2]).fold(lowest, f64::min);
                }
            }
            Ok(lowest)
        };
        let pulp_above_palm = -lowest_pad(&support, false)?;
        let palm_down_depth = -lowest_pad(&support, true)?;
        let support_tips = hand.fingertip_positions(&support)?;
        let reach = support_tips.iter().map(|p| p[0]).fold(0.0, f64::max);
        let pitched = pressing_rotation();
        let links = hand.forward_kinematics(&support)?;
        let mut pressing_depth: f64 = 0.0;
        for pad in hand.pads().map_err(|e| RigError::Pads(e.to_string()))? {
            if let Some((_, pose)) = links.iter().find(|(n, _)| *n == pad.link) {
                pressing_depth = pad.mesh.nodes().iter().map(|p| -(pitched * pose.transform_point(p))[2]).fold(pressing_depth, f64::max);
            }
        }
        let pressing_reach = -(pitched * hand.fingertip_positions(&support)?[Finger::Middle.index()])[1];
        // The palm's pads (on the palm link, in its frame).
        let (mut depth, mut along): (f64, (f64, f64)) = (0.0, (f64::INFINITY, f64::NEG_INFINITY));
        for pad in hand.pads().map_err(|e| RigError::Pads(e.to_string()))?.into_iter().filter(|p| p.link == "palm") {
            for n in pad.mesh.nodes() {
                depth = depth.max(-n[2]);
                along = (along.0.min(n[0]), along.1.max(n[0]));
            }
        }
        if !along.0.is_finite() {
            return Err(RigError::Pads("no pad on the palm".into()));
        }
        let (palm_pad_depth, palm_pad_middle) = (depth, 0.5 * (along.0 + along.1));
        Ok(Self {
            name,
            hand,
            support,
            pressing_depth,
            pressing_reach,
            pulp_above_palm,
            reach,
            palm_down_depth,
            palm_pad_depth,
            palm_pad_middle,
            support_tips,
            x,
        })
    }

    /// The fingertips' reach from the palm origin along the fingers, m.
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// The palm pose that puts the pulps, palm up, at height `z` with the fingertips at `tip_y`.
    fn under(&self, tip_y: f64, z: f64) -> Pose {
        Pose::new(palm_up(), Vector3::new(self.x, tip_y + self.reach, z - self.pulp_above_palm))
    }

    /// The palm pose, palm up, that puts the middle of the palm's pads at (`x`, `y`) and the
    /// pulps at height `z`, the fingers turned `yaw` (rad) from −y about the vertical, away from
    /// the bed's centre: palms that carry a part under its centre of mass while their fingertips
    /// keep clear of the die in front of which they came in.
    fn under_turned_out(&self, y: f64, z: f64, yaw: f64) -> Pose {
        let outwards = if self.x < 0.0 { -1.0 } else { 1.0 };
        let rotation = prehensa_sim::se3::rotation_about_axis(&Vector3::z(), outwards * yaw) * palm_up();
        let pad_middle = rotation * Vector3::new(self.palm_pad_middle, 0.0, 0.0);
        Pose::new(rotation, Vector3::new(self.x - pad_middle.x, y - pad_middle.y, z - self.pulp_above_palm))
    }

    /// As [`Self::under_turned_out`], turned out no further than it takes for every fingertip
    /// (the thumb's aside) to lie in front of `clear` (world y), in steps of `YAW_STEP`; turned
    /// out by `MAX_YAW` and still short of it, moved forwards until they are.
    fn under_clear_of(&self, y: f64, z: f64, clear: f64) -> Pose {
        let shortfall = |pose: &Pose| self.support_tips.iter().skip(1).map(|tip| clear - pose.transform_point(tip).y).fold(f64::NEG_INFINITY, f64::max);
        let mut pose = self.under_turned_out(y, z, 0.0);
        for k in 0..=(MAX_YAW / YAW_STEP).ceil() as usize {
            pose = self.under_turned_out(y, z, (k as f64 * YAW_STEP).min(MAX_YAW));
            if shortfall(&pose) <= 0.0 {
                return pose;
            }
        }
        pose.translation.y += shortfall(&pose);
        pose
    }

    /// The palm pose that stands the palm upright, fingers down, its palmar side towards the
    /// machine (−y), the palm pads' surface at `y` and their middle at height `z` — where a palm
    /// pushes on a sheet's front edge. Fingers down, each thumb points outwards, away from the
    /// sheet supports between the hands (fingers up, the thumbs pointed inwards and one caught
    /// on a support, holding its hand back and turning the part as it was pushed).
    pub fn pushing(&self, y: f64, z: f64) -> Pose {
        let rotation = Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0);
        Pose::new(rotation, Vector3::new(self.x, y + self.palm_pad_depth, z + self.palm_pad_middle))
    }

    /// The palm pose that lays the hand flat, palm first, on a plane of outward normal `normal`
    /// through `point`, fingers along `along` (in the plane), the deepest pad `press` into it.
    pub fn flat_on(&self, point: &Vector3<f64>, normal: &Vector3<f64>, along: &Vector3<f64>, press: f64) -> Pose {
        let x = along.normalize();
        let z = *normal;
        let y = z.cross(&x);
        let rotation = Matrix3::from_columns(&[x, y, z]);
        // The hand's middle over the point (the palm origin half its reach behind it).
        Pose::new(rotation, point + z * (self.palm_down_depth - press) - x * (0.5 * self.reach) + Vector3::new(self.x - point.x, 0.0, 0.0))
    }

    /// The palm pose, pressing a sheet with the fingers, that puts the middle fingertip at
    /// `tip_y` and the lowest pad at height `z`.
    fn pressing_on(&self, tip_y: f64, z: f64) -> Pose {
        Pose::new(pressing_rotation(), Vector3::new(self.x, tip_y + self.pressing_reach, z + self.pressing_depth))
    }

    /// The palm pose that puts the middle fingertip's pulp on an actuator at `button`, palm down,
    /// pressing it by `press`.
    fn on_button(&self, button: &Vector3<f64>, press: f64) -> Pose {
        let mut pose = self.pressing_on(button.y, button.z - press);
        pose.translation.x += button.x - self.x;
        pose
    }

    /// The palm pose, palm turned down by `turn` (0–1, a half turn about the fingers' line),
    /// that puts the fingertips at `tip_y` and the lowest pad at height `z` once turned.
    fn turned(&self, tip_y: f64, z: f64, turn: f64) -> Pose {
        let rotation = prehensa_sim::se3::rotation_about_axis(&Vector3::y(), std::f64::consts::PI * turn) * palm_up();
        let lift = turn * self.palm_down_depth - (1.0 - turn) * self.pulp_above_palm;
        Pose::new(rotation, Vector3::new(self.x, tip_y + self.reach, z + lift))
    }
}

/// A leg of the hands' way: where both palms go, and in how long, s; straight (poses blended),
/// or round the vertical through a point by an angle (rad), as a part turned on them.
#[derive(Clone, Copy, Debug)]
struct Leg {
    to: [Pose; 2],
    duration: f64,
    about: Option<(Vector3<f64>, f64)>,
}

/// The hands' way: the first leg's `to` is where it starts.
type Ways = Vec<Leg>;

/// A straight leg.
fn leg(to: [Pose; 2], duration: f64) -> Leg {
    Leg { to, duration, about: None }
}

/// `pose` turned by `angle` (rad) about the vertical through `centre`.
fn turned_about(pose: &Pose, centre: &Vector3<f64>, angle: f64) -> Pose {
    let turn = prehensa_sim::se3::rotation_about_axis(&Vector3::z(), angle);
    Pose::new(turn * pose.rotation, centre + turn * (pose.translation - centre))
}

/// How far from a part's centre of mass the palms' pads lift it by its sides on the stacking
/// table, m, for a part reaching `half_across` (m) either side: `TURN_GRIP_INSIDE` of its edges,
/// and `TURN_GRIP_OUTSIDE` of the table's sides, front and back, whichever is further.
fn side_reach(half_across: f64, table: &crate::workstation::StackTable) -> f64 {
    (half_across - TURN_GRIP_INSIDE).max(0.5 * table.width.max(table.depth) + TURN_GRIP_OUTSIDE)
}

/// Whether an operator with the hands `hands_apart` (m) can turn `part` end for end on the
/// stacking table before its bend `bend` (the part then bent on its lines before it): lifted on
/// the palms under its sides (`side_reach`) across its width and, after the first quarter turn,
/// across its longest flat stretch, the pads inside its edges and outside the table's.
pub fn turn_grip(part: &crate::sheet::Part, bend: usize, hands_apart: f64) -> Result<(), String> {
    let table = crate::workstation::stack_table_size(hands_apart);
    let needed = table.0.max(table.1) + 2.0 * (TURN_GRIP_INSIDE + TURN_GRIP_OUTSIDE);
    let flat = part.longest_flat(bend);
    if part.width.min(flat) < needed {
        return Err(format!(
            "expected a part at least {:.0} mm across both ways to turn end for end on the stacking table ({:.0} × {:.0} mm for hands {:.0} mm apart; the palms lift it by its sides beyond the table), got {:.0} mm wide and {:.0} mm across its longest flat stretch",
            needed * 1e3,
            table.0 * 1e3,
            table.1 * 1e3,
            hands_apart * 1e3,
            part.width * 1e3,
            flat * 1e3
        ));
    }
    Ok(())
}

/// The scripted operator of one part.
pub struct ScriptedOperator {
    pub params: OperatorParams,
    pub rigs: [HandRig; 2],
    pub stage: Stage,
    stage_start: f64,
    /// The sheet's bottom height on the die, m.
    shoulder: f64,
    thickness: f64,
    /// Where the supporting fingertips hold, m in front of the punch line.
    hold: f64,
    /// The sheet's back edge at the start, and at the gauge (world y), m.
    start_back: f64,
    gauge_back: f64,
    /// Seeded variations: a grip offset (m) and a timing factor.
    grip_jitter: f64,
    timing: f64,
    /// The sheet's chain (its front segment's pose is what a riding hand follows).
    sheet: prehensa_sim::MultiBody,
    /// A careless operator's grips relative to the front flange while it rides it.
    ride: Option<[Pose; 2]>,
    /// Where the withdrawal starts from.
    withdraw_from: [Pose; 2],
    /// The sheet's front edge (world y) once against the gauge, m.
    front_edge: f64,
    /// When the careless operator's hand on top started leaving, s.
    on_top_left: Option<f64>,
    /// Where the hand on top held the sheet at the pedal.
    on_top_pose: Pose,
    /// Where the hands rest while the operator presses the pedal (under the sheet for the first
    /// bend, on its front edge for the later ones).
    resting: [Pose; 2],
    /// Where each palm pushes the front edge from and to for the next bend (world y), m.
    push: [(f64, f64); 2],
    /// The further pushes made so far to square the part against the stops.
    squarings: usize,
    /// Where the finished part goes, if anywhere.
    stack: Option<crate::workstation::StackTable>,
    /// The hands' way now (taking the part to the stacking table, or turning it there).
    ways: Ways,
    /// Where in a turn the hands are: taking the part to the table (0), the two quarter turns
    /// (1, 2), carrying it back (3).
    turn_phase: usize,
    /// The end-for-end turns made (the part's front segment is its first after an odd number).
    turns: usize,
    /// No fingertip of a palm taking the finished part off goes behind this (world y), m.
    removal_clear: f64,
}

impl ScriptedOperator {
    /// An operator for a sheet of `depth` whose back edge starts `APPROACH` in front of the gauge
    /// stops at `gauge_back` (world y), bottom on the die's shoulder plane `shoulder`, laying the
    /// finished part on `stack` if there is one.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        params: OperatorParams,
        rigs: [HandRig; 2],
        sheet: prehensa_sim::MultiBody,
        shoulder: f64,
        thickness: f64,
        depth: f64,
        gauge_back: f64,
        die_half_width: f64,
        stack: Option<crate::workstation::StackTable>,
    ) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        let grip_jitter: f64 = rng.random_range(-0.005..0.005);
        let timing: f64 = rng.random_range(0.9..1.1);
        // The sheet is carried on the pulps under its centre of mass, fingertips just in front
        // of the die (a sheet held only at its front edge would drag its back on the die); a
        // careless operator holds closer, at the die's edge.
        let margin = if params.carefulness >= 0.5 { 0.012 } else { 0.003 };
        let hold = die_half_width + margin + 0.5 * grip_jitter.abs();
        let removal_clear = die_half_width + if params.carefulness >= 0.5 { CAREFUL_REMOVAL_CLEARANCE } else { CARELESS_REMOVAL_CLEARANCE };
        let withdraw_from = [Pose::identity(); 2];
        Self {
            params,
            rigs,
            stage: Stage::Settle,
            stage_start: 0.0,
            shoulder,
            thickness,
            hold,
            start_back: gauge_back + APPROACH,
            gauge_back,
            grip_jitter,
            timing,
            sheet,
            ride: None,
            withdraw_from,
            front_edge: gauge_back + depth,
            on_top_left: None,
            on_top_pose: Pose::identity(),
            resting: [Pose::identity(); 2],
            push: [(0.0, 0.0); 2],
            squarings: 0,
            stack,
            ways: Vec::new(),
            turn_phase: 0,
            turns: 0,
            removal_clear,
        }
    }

    /// The hands' ways removing the finished part to the stacking table, from where they
    /// withdrew: round in front of its front edge, low; in under it, the palms' pads under its
    /// centre of mass and the fingers turned out (`HandRig::under_clear_of`); up, lifting it off
    /// the die and the supports; forward, no harder than `CARRY_ACCELERATION`, until its centre
    /// of mass stands over the table's middle; down beside the table, which the part comes to lie
    /// across, slowing to set it down; on down clear of it and out forwards. With
    /// `clear_of_supports` (a part to be turned there), it comes down in front of the supports'
    /// ends and slides in under them (`SLIDE_ABOVE`) if it would come down on them. None without
    /// a table or a part on the press.
    fn removal_ways(&self, sim: &Simulation, clear_of_supports: bool) -> Result<Option<Ways>, SimulationError> {
        let Some(table) = self.stack else { return Ok(None) };
        let (back, front) = crate::workstation::sheet_extent(sim, &self.sheet, |_| true)?;
        if !front.is_finite() {
            return Ok(None);
        }
        let low = self.shoulder - SINK - 0.03;
        let lifted = self.shoulder + REMOVE_LIFT;
        let laid = table.top_centre.z - SINK;
        let leg_time = self.duration(REGRASP_LEG);
        // The palms' pads under the part's centre of mass, the fingers turned out as far as it
        // takes to keep them `removal_clear` in front of the die (a bent part's centre of mass
        // lies near the bend: palms reaching in straight, its weight lay on the fingertips, whose
        // light phalanges made each step of the carry 5-18 ms).
        let centre = crate::workstation::sheet_centre_of_mass(sim, &self.sheet)?;
        let at = |z: f64, forward: f64| self.rigs.each_ref().map(|rig| rig.under_clear_of(centre.y + forward, z, self.removal_clear + forward));
        let carry = table.top_centre.y - centre.y;
        let mut ways = vec![
            leg(self.withdraw_from, 0.0),
            leg(self.rigs.each_ref().map(|rig| rig.under(front + 0.1, low)), leg_time),
            leg(at(low, 0.0), leg_time),
            leg(at(lifted, 0.0), self.duration(LOWER)),
        ];
        // A part to be turned there comes down in front of the supports' ends and slides in under
        // them over the table's middle (lowered there, a deep part came down on their ends).
        let past = table.supports_end + SUPPORTS_CLEARANCE - (back + carry);
        if clear_of_supports && past > 0.0 {
            ways.extend([
                leg(at(lifted, carry + past), self.carry_time(carry + past)),
                leg(at(table.top_centre.z + SLIDE_ABOVE, carry + past), self.duration(LOWER)),
                leg(at(table.top_centre.z + SLIDE_ABOVE, carry), self.duration(LOWER)),
            ]);
        } else {
            ways.push(leg(at(lifted, carry), self.carry_time(carry)));
        }
        ways.extend([
            leg(at(table.top_centre.z + SET_DOWN, carry), self.duration(LOWER)),
            leg(at(laid, carry), self.duration(LOWER)),
            leg(at(table.top_centre.z - BELOW_TABLE, carry), self.duration(LOWER)),
            leg(at(table.top_centre.z - BELOW_TABLE, carry + 0.15), self.duration(WITHDRAW)),
        ]);
        Ok(Some(ways))
    }

    /// How long carrying a part `distance` (m) on the palms takes: the nominal time, or longer so
    /// that its peak acceleration stays within `CARRY_ACCELERATION`.
    fn carry_time(&self, distance: f64) -> f64 {
        self.duration(CARRY_AWAY).max((MINIMUM_JERK_PEAK_ACCELERATION * distance.abs() / CARRY_ACCELERATION).sqrt())
    }

    /// The hands' way for phase `phase` of an end-for-end turn on the stacking table, from where
    /// they are (`withdraw_from`); None without a table or a part.
    ///
    /// - 0: off the press onto the table, as a finished part (`removal_ways`, without leaving).
    /// - 1 and 2: a quarter turn. The palms in under the part's sides where it overhangs the
    ///   table, up, lifting it, forwards clear of the supports, up above them, round its centre of
    ///   mass by a quarter turn on them, down in front of the supports, back over the table,
    ///   setting it down, on down, and out sideways, turning back palm up fingers to the machine,
    ///   to come in under its new sides.
    /// - 3: back onto the press: in under its centre of mass (as to take it off, fingers turned
    ///   out clear of the die), up off the table, forwards clear of the supports, up to the press's
    ///   height, back over the die until its back stands `SHORT_OF_STOPS` in front of the next
    ///   bend's stops, down onto the die and the supports, and down clear of it.
    fn turn_ways(&self, sim: &Simulation, cycle: &BendingCycle, phase: usize) -> Result<Option<Ways>, SimulationError> {
        let Some(table) = self.stack else { return Ok(None) };
        if phase == 0 {
            return Ok(self.removal_ways(sim, true)?.map(|mut ways| {
                ways.pop();
                ways
            }));
        }
        let centre = crate::workstation::sheet_centre_of_mass(sim, &self.sheet)?;
        let (low, high) = crate::workstation::sheet_bounds(sim, &self.sheet)?;
        let (back, front) = (low.y, high.y);
        if !(back.is_finite() && front.is_finite()) {
            return Ok(None);
        }
        let top = table.top_centre.z;
        let below = top - BELOW_TABLE;
        let leg_time = self.duration(REGRASP_LEG);
        let lower = self.duration(LOWER);
        let from = self.withdraw_from;
        // The palms lift it by its sides, their pads' middles `TURN_GRIP_INSIDE` of its side edges
        // (each thumb, palmar of the palm, past the edge as when carried to the gauges).
        let reach = side_reach((centre.x - low.x).min(high.x - centre.x), &table);
        if phase <= 2 {
            // Under its sides, fingers to the machine, level with its centre of mass.
            // The palms `forward` (m) in front of where they lift it.
            let grip = |z: f64, forward: f64| {
                self.rigs.each_ref().map(|rig| {
                    let mut pose = rig.under_turned_out(centre.y + forward, z, 0.0);
                    pose.translation.x += centre.x + rig.x.signum() * reach - rig.x;
                    pose
                })
            };
            let quarter = std::f64::consts::FRAC_PI_2;
            let turned = |z: f64, forward: f64| {
                grip(z, 0.0).map(|pose| {
                    let mut pose = turned_about(&pose, &centre, quarter);
                    pose.translation.y += forward;
                    pose
                })
            };
            // The part is turned above the supports' height (its corners sweep further than its
            // sides, and the hands round it would meet the table's corners lower down), so it
            // comes up, and goes down, only where it lies clear of their ends: drawn forwards
            // just above the table first (its back may lie under their ends), and, turned a
            // quarter (its back now what was its right-hand side), as far forwards as that takes.
            let clear = table.supports_end + SUPPORTS_CLEARANCE;
            let forward = (clear - back).max(0.0);
            let forward_turned = (clear - (centre.y - (centre.x - low.x))).max(forward);
            let raised = self.shoulder + REMOVE_LIFT;
            // Set down, the hands go out sideways past its sides, and turn back palm up fingers
            // to the machine, to come in under them next.
            let half_across = (centre.y - back).max(front - centre.y);
            let out = {
                let mut poses = grip(below, 0.0);
                for (pose, (rig, turned)) in poses.iter_mut().zip(self.rigs.iter().zip(turned(below, 0.0))) {
                    pose.translation.x = centre.x + rig.x.signum() * (half_across + 0.1);
                    pose.translation.y = turned.translation.y;
                }
                poses
            };
            let pivot = centre + Vector3::new(0.0, forward, 0.0);
            // From the lift off the table (leg 3) to the landing on it (leg 11) the part is on
            // the palms.
            return Ok(Some(self.carried(
                vec![
                    leg(from, 0.0),
                    leg(grip(below, 0.0), leg_time),
                    leg(grip(top - SINK, 0.0), lower),
                    leg(grip(top + SLIDE_ABOVE, 0.0), lower),
                    leg(grip(top + SLIDE_ABOVE, forward), lower),
                    leg(grip(raised, forward), lower),
                    Leg { to: turned(raised, forward), duration: self.duration(TURN), about: Some((pivot, quarter)) },
                    leg(turned(raised, forward_turned), lower),
                    leg(turned(top + SLIDE_ABOVE, forward_turned), lower),
                    leg(turned(top + SLIDE_ABOVE, 0.0), lower),
                    leg(turned(top + SET_DOWN, 0.0), lower),
                    leg(turned(top - SINK, 0.0), lower),
                    leg(turned(below, 0.0), lower),
                    leg(out, self.duration(WITHDRAW)),
                ],
                3..12,
            )));
        }
        // Where the part goes on the press: its back this far in front of the next bend's stops,
        // which stand `gauge_x` behind the die axis.
        let shift = -cycle.programme[cycle.bend].gauge_x + SHORT_OF_STOPS - back;
        let at = |z: f64, offset: f64| {
            self.rigs.each_ref().map(|rig| {
                let mut pose = rig.under_clear_of(centre.y + shift + offset, z, self.removal_clear + offset);
                pose.translation.x += centre.x + rig.x.signum() * reach - rig.x;
                pose
            })
        };
        let on_table = -shift;
        // Lifted off the table, it is drawn forwards clear of the supports' ends (turned, its
        // back may lie under them) before it rises to their height.
        let clear = on_table + (table.supports_end + SUPPORTS_CLEARANCE - back).max(0.0);
        // On the palms from the lift off the table (leg 3) to the landing on the die (leg 8).
        Ok(Some(self.carried(
            vec![
                leg(from, 0.0),
                leg(at(below, on_table), leg_time),
                leg(at(top - SINK, on_table), lower),
                leg(at(top + SLIDE_ABOVE, on_table), lower),
                leg(at(top + SLIDE_ABOVE, clear), lower),
                leg(at(self.shoulder + REMOVE_LIFT, clear), lower),
                leg(at(self.shoulder + REMOVE_LIFT, 0.0), self.carry_time(clear)),
                leg(at(self.shoulder + SET_DOWN, 0.0), lower),
                leg(at(self.shoulder - SINK, 0.0), lower),
                leg(at(self.shoulder - SINK - 0.03, 0.0), lower),
            ],
            3..9,
        )))
    }

    /// `ways` with its legs `on_palms` (the part lying on the palms) made no faster than keeps
    /// each palm's peak acceleration within `CARRY_ACCELERATION`, however fast the operator: put
    /// down at the pace of the other lowerings (0.14 m in 0.3 s at speed 1.3, 8 m/s² down),
    /// the part all but floated on the palms, slid onto a thumb and was pinned by it on the table.
    fn carried(&self, mut ways: Ways, on_palms: std::ops::Range<usize>) -> Ways {
        let legs = ways.len();
        for k in on_palms.filter(|k| *k >= 1 && *k < legs) {
            let distance = (0..2).map(|i| (ways[k].to[i].translation - ways[k - 1].to[i].translation).norm()).fold(0.0, f64::max);
            // A turn's palms go round an arc, longer than the chord between its ends.
            let distance = ways[k].about.map_or(distance, |(_, angle)| distance * (0.5 * angle).abs() / (0.5 * angle).abs().sin().max(1e-9));
            ways[k].duration = ways[k].duration.max((MINIMUM_JERK_PEAK_ACCELERATION * distance / CARRY_ACCELERATION).sqrt());
        }
        ways
    }

    /// Sets the hands to push the part, as it lies on the press, by its front edge to the next
    /// bend's stops (its flange's outer face, or its edge, to go there: the part pushed that far)
    /// and starts the hands' way round to it; done with the part when nothing of it is where a
    /// part on the die would be.
    fn prepare_push(&mut self, sim: &Simulation, cycle: &BendingCycle, t: f64) -> Result<(), SimulationError> {
        let gaps = self.gaps_to_stops(sim, cycle)?;
        let (_, front) = crate::workstation::sheet_extent(sim, &self.sheet, |_| true)?;
        let on_press = crate::workstation::sheet_centre_of_mass(sim, &self.sheet)?.z > self.shoulder - 0.05;
        if !(gaps.iter().all(|g| g.is_finite()) && front.is_finite() && on_press) {
            self.advance(Stage::Done, t);
            return Ok(());
        }
        self.front_edge = front;
        for (i, gap) in gaps.iter().enumerate() {
            // Where this palm meets the front edge (a part turned a little meets one palm before
            // the other).
            let (_, front) = crate::workstation::sheet_edges_at(sim, &self.sheet, |_| true, self.rigs[i].x)?;
            self.push[i] = (front + PALM_GAP, front - gap - PUSH_PAST);
        }
        self.squarings = 0;
        self.advance(Stage::Regrasp, t);
        Ok(())
    }

    /// The palms' poses `elapsed` into the hands' current way (held at its end).
    fn along_ways(&self, elapsed: f64) -> [Pose; 2] {
        let (k, s) = self.way_leg(elapsed);
        let (from, to) = (&self.ways[k], &self.ways[k + 1]);
        [0, 1].map(|i| match to.about {
            None => blend(&from.to[i], &to.to[i], minimum_jerk(s)),
            Some((centre, angle)) => turned_about(&from.to[i], &centre, angle * minimum_jerk(s)),
        })
    }

    /// Whether `elapsed` is past the end of the hands' current way.
    fn ways_done(&self, elapsed: f64) -> bool {
        let (k, s) = self.way_leg(elapsed);
        k + 2 == self.ways.len() && s >= 1.0
    }

    /// For each hand, the part's gap to the stops at the gauge finger nearest that hand, m
    /// (`workstation::gaps_at_gauge_fingers`).
    fn gaps_to_stops(&self, sim: &Simulation, cycle: &BendingCycle) -> Result<[f64; 2], SimulationError> {
        let fingers = crate::workstation::gaps_at_gauge_fingers(sim, &self.sheet, &cycle.machine, cycle.programme[cycle.bend].gauge_x)?;
        Ok(self.rigs.each_ref().map(|rig| fingers.iter().min_by(|a, b| (a.0 - rig.x).abs().total_cmp(&(b.0 - rig.x).abs())).map_or(f64::INFINITY, |f| f.1)))
    }

    fn duration(&self, nominal: f64) -> f64 {
        nominal * self.timing / self.params.speed.max(1e-3)
    }

    fn advance(&mut self, stage: Stage, t: f64) {
        self.stage = stage;
        self.stage_start = t;
    }

    /// The operator's targets for the coming step and its commands to the machine.
    fn script(&mut self, t: f64, cycle: &BendingCycle, sim: &mut Simulation, last: &StepReport) -> Result<OperatorCommand, SimulationError> {
        let elapsed = t - self.stage_start;
        let careful = self.params.carefulness >= 0.5;
        let carry_z = self.shoulder + CARRY_HEIGHT - 2e-4;
        let lifted_z = carry_z + TAKE_UP;
        // Laid down: a careful operator's hands sink clear of the sheet; a careless one keeps
        // them touching it, ready to follow it.
        let laid_z = if careful { self.shoulder - SINK } else { self.shoulder - 2e-4 + 0.5 * TAKE_UP };
        let pushed = self.hold - OVERSHOOT;
        let mut command = OperatorCommand::default();
        let under = |rig: &HandRig, tip_y: f64, z: f64| rig.under(tip_y, z);
        let poses: [Pose; 2];
        match self.stage {
            Stage::Settle => {
                let s = minimum_jerk(elapsed / 0.3);
                poses = [0, 1].map(|i| under(&self.rigs[i], self.hold + APPROACH, carry_z + s * TAKE_UP));
                if elapsed >= 0.3 && cycle.phase == CyclePhase::Ready {
                    self.advance(Stage::Carry, t);
                }
            }
            Stage::Carry => {
                let s = minimum_jerk(elapsed / self.duration(CARRY));
                let y = self.hold + APPROACH + s * (pushed - self.hold - APPROACH);
                poses = [0, 1].map(|i| under(&self.rigs[i], y, lifted_z));
                if s >= 1.0 {
                    self.advance(Stage::Lower, t);
                }
            }
            Stage::Lower => {
                let s = minimum_jerk(elapsed / self.duration(LOWER));
                poses = [0, 1].map(|i| under(&self.rigs[i], pushed, lifted_z + s * (laid_z - lifted_z)));
                if s >= 1.0 {
                    self.resting = [0, 1].map(|i| under(&self.rigs[i], pushed, laid_z));
                    self.advance(Stage::Pedal, t);
                }
            }
            Stage::Pedal => {
                let mut held = self.resting;
                // A careless operator first puts the other hand on top of the sheet, its
                // fingertips under the punch, holding it flat; then the pedal.
                let mut wait = self.params.reaction_time * self.timing;
                if let Some(buttons) = self.params.buttons {
                    // Both hands to the actuators and on them; the control starts the stroke.
                    // Down off the sheet (a hand sliding out from under it would drag it off the
                    // gauges), out past its front edge as it is, and only there turned palm down
                    // onto the actuators (turning under the sheet, the fingers would sweep it).
                    let leg = self.duration(TO_BUTTONS);
                    let k = ((elapsed / leg).floor() as usize).min(2);
                    let s = minimum_jerk((elapsed - k as f64 * leg) / leg);
                    held = [0, 1].map(|i| {
                        let mut low = self.resting[i];
                        low.translation.z -= 0.04;
                        let mut clear = low;
                        clear.translation.y += self.front_edge + 0.12 - (self.resting[i].translation.y - self.rigs[i].reach);
                        let ways = [self.resting[i], low, clear, self.rigs[i].on_button(&buttons[i], self.thickness)];
                        blend(&ways[k], &ways[k + 1], s)
                    });
                    wait += 3.0 * leg;
                } else if !careful && self.params.reach_after_pedal.is_none() {
                    held[1] = self.on_top(&self.rigs[1], elapsed, laid_z);
                    wait += ON_TOP_LEGS as f64 * self.duration(LEG);
                }
                poses = held;
                command.run = elapsed >= wait;
                if command.run && self.params.buttons.is_some() && cycle.phase != CyclePhase::Stroke {
                    // On the actuators, the stroke not started yet.
                } else if command.run {
                    self.advance(Stage::Stroke, t);
                    self.on_top_left = None;
                    self.on_top_pose = poses[1];
                    self.front_edge = crate::workstation::sheet_extent(sim, &self.sheet, |_| true)?.1;
                    if !careful && self.params.buttons.is_none() {
                        // Hold on to the front flange: the grip relative to it, followed from now on.
                        let front = self.front_flange(sim)?;
                        self.ride = Some([0, 1].map(|i| front.inverse().compose(&self.resting[i])));
                    }
                }
            }
            Stage::Stroke if self.params.buttons.is_some() => {
                // Both hands held on the actuators until the tools have closed.
                let buttons = self.params.buttons.unwrap_or([Vector3::zeros(); 2]);
                poses = [0, 1].map(|i| self.rigs[i].on_button(&buttons[i], self.thickness));
                command.run = true;
                let closed = matches!(cycle.ram.phase, RamPhase::Decompression | RamPhase::Return | RamPhase::TopDeadCentre);
                if closed || cycle.phase != CyclePhase::Stroke {
                    self.withdraw_from = poses;
                    self.advance(Stage::Withdraw, t);
                }
            }
            Stage::Stroke => {
                command.run = true;
                match self.ride {
                    Some(grips) => {
                        // Riding the flange up as it rises (the sheet follow-up).
                        let front = self.front_flange(sim)?;
                        let mut both = grips.map(|g| front.compose(&g));
                        // The other hand goes round the front edge and holds the sheet flat on
                        // top with its fingertips under the punch, until the punch is close.
                        let gap = crate::workstation::punch_tip_height(&cycle.machine, cycle.ram.state.position) - (self.shoulder + self.thickness);
                        // It leaves when the punch comes close (foreseen: at once), or a reaction
                        // time after the ram stops (a protective device's trip) or the punch
                        // touches it.
                        let stopped = matches!(cycle.ram.phase, RamPhase::Stopping | RamPhase::Stopped);
                        let touched = touching(sim, last, self.rigs[1].name, crate::workstation::RAM);
                        if self.on_top_left.is_none() {
                            if gap < self.params.leave_punch_at {
                                self.on_top_left = Some(t);
                            } else if stopped || touched {
                                self.on_top_left = Some(t + self.params.reaction_time * self.timing);
                            }
                        }
                        both[1] = match (self.on_top_left, self.params.reach_after_pedal) {
                            (Some(t0), _) => self.leave_punch(&self.rigs[1], t - t0),
                            (None, None) => self.on_top_pose,
                            (None, Some(delay)) => {
                                let pose = self.on_top(&self.rigs[1], elapsed - delay, laid_z);
                                self.on_top_pose = pose;
                                pose
                            }
                        };
                        poses = both;
                    }
                    None => {
                        // Hands down and away before the punch reaches the sheet.
                        poses = self.resting;
                        self.advance(Stage::Withdraw, t);
                    }
                }
                if cycle.phase != CyclePhase::Stroke {
                    self.withdraw_from = poses;
                    self.advance(Stage::Withdraw, t);
                }
            }
            Stage::Withdraw => {
                command.run = cycle.phase == CyclePhase::Stroke;
                let s = minimum_jerk(elapsed / self.duration(WITHDRAW));
                let from = self.withdraw_from;
                poses = [0, 1].map(|i| {
                    let mut p = from[i];
                    p.translation += Vector3::new(0.0, 0.15 * s, -0.04 * minimum_jerk(2.0 * elapsed / self.duration(WITHDRAW)));
                    p
                });
                if s >= 1.0 && cycle.phase != CyclePhase::Stroke {
                    self.withdraw_from = poses;
                    if cycle.phase == CyclePhase::Finished {
                        match self.removal_ways(sim, false)? {
                            Some(ways) => {
                                self.ways = ways;
                                self.advance(Stage::Remove, t);
                            }
                            None => self.advance(Stage::Done, t),
                        }
                    } else if cycle.programme[cycle.bend].turn == Turn::EndForEnd {
                        match self.turn_ways(sim, cycle, 0)? {
                            Some(ways) => {
                                self.ways = ways;
                                self.turn_phase = 0;
                                self.advance(Stage::Turn, t);
                            }
                            None => self.advance(Stage::Done, t),
                        }
                    } else {
                        self.prepare_push(sim, cycle, t)?;
                    }
                }
            }
            Stage::Regrasp => {
                // Forward under the part and out in front of its front edge, low (a hand that
                // was above the sheet comes down in front of it), turning palm up; then up,
                // upright, the palms a little in front of the edge.
                let leg = self.duration(REGRASP_LEG);
                let height = self.shoulder + 0.5 * self.thickness;
                let low = self.shoulder - SINK - 0.03;
                let ways =
                    [0, 1].map(|i| [self.withdraw_from[i], under(&self.rigs[i], self.front_edge + 0.1, low), self.rigs[i].pushing(self.push[i].0, height)]);
                let k = usize::from(elapsed >= leg);
                let s = minimum_jerk((elapsed - k as f64 * leg) / leg);
                poses = [0, 1].map(|i| blend(&ways[i][k], &ways[i][k + 1], s));
                if elapsed >= 2.0 * leg && cycle.phase == CyclePhase::Ready {
                    self.advance(Stage::Push, t);
                }
            }
            Stage::Push => {
                let s = minimum_jerk(elapsed / self.duration(if self.squarings == 0 { PUSH } else { SQUARE }));
                let height = self.shoulder + 0.5 * self.thickness;
                let push = self.push;
                poses = [0, 1].map(|i| self.rigs[i].pushing(push[i].0 + s * (push[i].1 - push[i].0), height));
                if s >= 1.0 {
                    let gaps = self.gaps_to_stops(sim, cycle)?;
                    if self.squarings < SQUARINGS && gaps.iter().any(|g| *g > SQUARE_TOLERANCE) {
                        // Off a stop on one side: that side's palm pushes on by its gap, and
                        // harder each time the part did not follow (its friction on the die
                        // can hold it against a push that only takes up the gap).
                        for (i, gap) in gaps.iter().enumerate() {
                            let harder = if *gap > SQUARE_TOLERANCE { SQUARE_PRESS * 2f64.powi(self.squarings as i32) } else { 0.0 };
                            self.push[i] = (push[i].1, push[i].1 - gap.max(0.0) - harder);
                        }
                        self.squarings += 1;
                        self.advance(Stage::Push, t);
                    } else {
                        self.resting = poses;
                        self.advance(Stage::Pedal, t);
                    }
                }
            }
            Stage::Remove => {
                poses = self.along_ways(elapsed);
                if self.ways_done(elapsed) {
                    self.withdraw_from = poses;
                    self.advance(Stage::Done, t);
                }
            }
            Stage::Turn => {
                poses = self.along_ways(elapsed);
                if self.ways_done(elapsed) {
                    self.withdraw_from = poses;
                    if self.turn_phase == 3 {
                        self.turns += 1;
                        self.prepare_push(sim, cycle, t)?;
                    } else {
                        self.turn_phase += 1;
                        match self.turn_ways(sim, cycle, self.turn_phase)? {
                            Some(ways) => {
                                self.ways = ways;
                                self.advance(Stage::Turn, t);
                            }
                            None => self.advance(Stage::Done, t),
                        }
                    }
                }
            }
            Stage::Done => {
                poses = self.withdraw_from;
            }
        }
        if !matches!(self.stage, Stage::Withdraw | Stage::Regrasp | Stage::Remove | Stage::Turn | Stage::Done) {
            self.withdraw_from = poses;
        }
        // After a protective device's stop (latched), the operator resets the machine once the
        // hands are out: the ram goes back up and the pedal makes the stroke again.
        let hands_out = careful || self.on_top_left.is_some_and(|t0| t - t0 >= self.duration(WITHDRAW));
        if cycle.ram.faulted && cycle.ram.phase == RamPhase::Stopped && hands_out {
            command.reset = true;
        }
        for (rig, pose) in self.rigs.iter().zip(poses) {
            sim.set_hand_target(rig.name, Some(pose), None, Some(&rig.support), None)?;
        }
        Ok(command)
    }

    /// The careless operator's other hand before the pedal, `elapsed` after the sheet was laid
    /// down: from where it rested (under the sheet, or on its front edge) down, out past the
    /// front edge, up while turning palm down, back over the sheet to the punch line, down onto
    /// it.
    fn on_top(&self, rig: &HandRig, elapsed: f64, laid_z: f64) -> Pose {
        let elapsed = elapsed.max(0.0);
        let top = self.shoulder + self.thickness;
        let out = self.front_edge + 0.03;
        let under_tip = -0.002;
        let start = self.resting[1];
        let ways = [
            start,
            Pose::new(start.rotation, start.translation - Vector3::new(0.0, 0.0, 0.03)),
            rig.turned(out, laid_z - 0.03, 0.0),
            rig.turned(out, top + 0.06, 1.0),
            rig.pressing_on(under_tip, top + 0.02),
            rig.pressing_on(under_tip, top + 5e-4),
        ];
        let leg = self.duration(LEG);
        let k = ((elapsed / leg).floor() as usize).min(ways.len() - 2);
        let s = minimum_jerk((elapsed - k as f64 * leg) / leg);
        blend(&ways[k], &ways[k + 1], s)
    }

    /// The hand on top, `left` s after it started leaving (held while negative): out from under the punch along the
    /// sheet first (rising would meet the descending punch), then past the front edge and high,
    /// clear of the flange's sweep.
    fn leave_punch(&self, rig: &HandRig, left: f64) -> Pose {
        let from = self.on_top_pose;
        let top = self.shoulder + self.thickness;
        let out = minimum_jerk(left / self.duration(WITHDRAW));
        let up = minimum_jerk(left / self.duration(WITHDRAW) - 0.3);
        let mut to = rig.pressing_on(self.front_edge + 0.15, top + 0.2);
        to.translation.z = from.translation.z + up * (to.translation.z - from.translation.z);
        to.translation.y = from.translation.y + out * (to.translation.y - from.translation.y);
        to.translation.x = from.translation.x;
        to
    }

    /// The leg of the hands' current way `elapsed` after it began (the way-point it leaves) and how far along
    /// it (0–1).
    fn way_leg(&self, elapsed: f64) -> (usize, f64) {
        let mut start = 0.0;
        for k in 0..self.ways.len().saturating_sub(1) {
            let duration = self.ways[k + 1].duration;
            if elapsed < start + duration || k + 2 == self.ways.len() {
                return (k, ((elapsed - start) / duration.max(1e-9)).clamp(0.0, 1.0));
            }
            start += duration;
        }
        (0, 0.0)
    }

    /// The world pose of the sheet's front segment (the one the hands hold): its last, or its
    /// first once turned end for end.
    fn front_flange(&self, sim: &Simulation) -> Result<Pose, SimulationError> {
        let index = if self.turns % 2 == 1 { 0 } else { self.sheet.bodies().len() - 1 };
        crate::workstation::segment_pose(sim, &self.sheet, index)
    }

    /// The seeded grip offset, m (reported).
    pub fn grip_jitter(&self) -> f64 {
        self.grip_jitter
    }

    /// Where the sheet's back edge ends up against the gauge (world y), m.
    pub fn gauge_back(&self) -> f64 {
        self.gauge_back
    }
}

impl Operator for ScriptedOperator {
    fn rigs(&self) -> &[HandRig; 2] {
        &self.rigs
    }

    /// Palms up under the sheet at its start.
    fn initial(&self) -> [(Pose, Vec<f64>); 2] {
        let z = self.shoulder + CARRY_HEIGHT - 2e-4;
        self.rigs.clone().map(|r| (r.under(self.hold + APPROACH, z), r.support.clone()))
    }

    /// The back edge `APPROACH` in front of the gauge, carried `CARRY_HEIGHT` above the die.
    fn sheet_start(&self) -> Pose {
        Pose::from_translation(Vector3::new(0.0, self.start_back, self.shoulder + CARRY_HEIGHT + 0.5 * self.thickness))
    }

    fn step(&mut self, t: f64, cycle: &BendingCycle, sim: &mut Simulation, last: &StepReport) -> Result<OperatorCommand, SimulationError> {
        self.script(t, cycle, sim, last)
    }

    fn carrying(&self) -> bool {
        self.stage == Stage::Carry
    }

    fn done(&self) -> bool {
        self.stage == Stage::Done
    }

    fn stage_name(&self) -> &'static str {
        match self.stage {
            Stage::Settle => "settle",
            Stage::Carry => "carry to the gauges",
            Stage::Lower => "lay on the die",
            Stage::Pedal => "pedal",
            Stage::Stroke => "hold during the stroke",
            Stage::Withdraw => "withdraw",
            Stage::Regrasp => "hands to the part's front edge",
            Stage::Push => "push it to the gauges",
            Stage::Remove => "remove and stack",
            Stage::Turn => "turn it end for end",
            Stage::Done => "done",
        }
    }
}

/// Signed distance (m) from a point to the danger zone between the punch and the die: the slab
/// of the die opening's width along the working length, from the die's shoulder plane up to the
/// punch tip; negative inside.
pub fn danger_distance(p: &Vector3<f64>, half_width: f64, half_length: f64, bottom: f64, top: f64) -> f64 {
    let centre = Vector3::new(0.0, 0.0, 0.5 * (bottom + top));
    let half = Vector3::new(half_length, half_width, 0.5 * (top - bottom).max(0.0));
    let d = (p - centre).abs() - half;
    let outside = d.map(|x| x.max(0.0)).norm();
    let inside = d.max().min(0.0);
    outside + inside
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_blend_between_palm_up_poses_keeps_the_palm_up() {
        // Every palm-up pose is a half turn; the iterative rotation extraction took one of these
        // for the identity and swung the hand fingers up through the part it went to carry.
        let flat = Pose::new(palm_up(), Vector3::zeros());
        for yaw in [0.3, 1.2, std::f64::consts::FRAC_PI_2, -1.2] {
            let turned = Pose::new(prehensa_sim::se3::rotation_about_axis(&Vector3::z(), yaw) * palm_up(), Vector3::zeros());
            for k in 0..=10 {
                let s = k as f64 / 10.0;
                let r = blend(&flat, &turned, s).rotation;
                assert!((r.column(2) - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12, "yaw {yaw} at {s}: {r}");
                assert!(r.column(0).z.abs() < 1e-12);
            }
            assert!((blend(&flat, &turned, 1.0).rotation - turned.rotation).norm() < 1e-12);
        }
    }

    #[test]
    fn palms_under_a_centre_of_mass_turn_their_fingers_out_clear_of_the_die() {
        for (name, side, x) in [(RIGHT, prehensa_hand::Side::Right, -0.21), (LEFT, prehensa_hand::Side::Left, 0.21)] {
            let rig = HandRig::new(name, Hand::default_hand(side), x).unwrap();
            let tips = |pose: &Pose| rig.support_tips.iter().skip(1).map(|t| pose.transform_point(t)).collect::<Vec<_>>();
            // Straight in, the fingertips of a palm centred 0.13 m in front of the die axis lie
            // behind 0.05 m (over the die); turned out, they clear it, the palm still up and its
            // pads' middle where it was asked.
            let straight = rig.under_turned_out(0.13, 1.0, 0.0);
            assert!(tips(&straight).iter().any(|p| p.y < 0.05));
            let pose = rig.under_clear_of(0.13, 1.0, 0.05);
            assert!(tips(&pose).iter().all(|p| p.y >= 0.05 - 1e-12), "{:?}", tips(&pose));
            assert!((pose.rotation.column(2) - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
            let pad_middle = pose.transform_point(&Vector3::new(rig.palm_pad_middle, 0.0, 0.0));
            assert!((pad_middle.x - x).abs() < 1e-12 && (pad_middle.y - 0.13).abs() < 1e-12);
            assert!(tips(&pose).iter().all(|p| p.x.abs() > x.abs()), "turned outwards, away from the bed's centre");
            // Turned out as far as it goes, a line it cannot clear is met by moving forwards.
            let far = rig.under_clear_of(0.13, 1.0, 0.3);
            assert!(tips(&far).iter().all(|p| p.y >= 0.3 - 1e-12));
        }
    }

    #[test]
    fn minimum_jerk_is_smooth_and_bounded() {
        assert_eq!(minimum_jerk(-1.0), 0.0);
        assert_eq!(minimum_jerk(2.0), 1.0);
        assert!((minimum_jerk(0.5) - 0.5).abs() < 1e-15);
        // Zero speed at both ends (finite differences).
        let e = 1e-6;
        assert!(minimum_jerk(e) / e < 1e-9 && (1.0 - minimum_jerk(1.0 - e)) / e < 1e-9);
    }

    #[test]
    fn danger_distance_signs() {
        // Zone: |y| ≤ 8 mm, |x| ≤ 1.5 m, z from 1.0 to 1.2.
        assert!((danger_distance(&Vector3::new(0.0, 0.0, 1.1), 0.008, 1.5, 1.0, 1.2) + 0.008).abs() < 1e-12);
        assert!((danger_distance(&Vector3::new(0.0, 0.05, 1.1), 0.008, 1.5, 1.0, 1.2) - 0.042).abs() < 1e-12);
        assert!((danger_distance(&Vector3::new(0.0, 0.0, 1.3), 0.008, 1.5, 1.0, 1.2) - 0.1).abs() < 1e-12);
    }
}
