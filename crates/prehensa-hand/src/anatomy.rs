//! The hand's parts and their names: fingers, joints in kinematic order, sides.

use std::fmt;

/// Which hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// Right hand.
    Right,
    /// Left hand (the mirror image of the right).
    Left,
}

impl Side {
    /// Parses `"right"` or `"left"`.
    pub fn parse(s: &str) -> Option<Side> {
        match s {
            "right" => Some(Side::Right),
            "left" => Some(Side::Left),
            _ => None,
        }
    }

    /// `"right"` or `"left"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Side::Right => "right",
            Side::Left => "left",
        }
    }
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The five digits, in the order the model and every joint vector use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Finger {
    /// Digit I.
    Thumb,
    /// Digit II.
    Index,
    /// Digit III.
    Middle,
    /// Digit IV.
    Ring,
    /// Digit V.
    Little,
}

impl Finger {
    /// All fingers in model order.
    pub const ALL: [Finger; 5] = [Finger::Thumb, Finger::Index, Finger::Middle, Finger::Ring, Finger::Little];

    /// Lower-case name used in files and link names.
    pub fn name(self) -> &'static str {
        match self {
            Finger::Thumb => "thumb",
            Finger::Index => "index",
            Finger::Middle => "middle",
            Finger::Ring => "ring",
            Finger::Little => "little",
        }
    }

    /// Parses a finger name.
    pub fn parse(s: &str) -> Option<Finger> {
        Finger::ALL.into_iter().find(|f| f.name() == s)
    }

    /// Position in [`Finger::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Names of the three segments, proximal to distal (the thumb's first is its metacarpal).
    pub fn segment_names(self) -> [&'static str; 3] {
        match self {
            Finger::Thumb => ["metacarpal", "proximal", "distal"],
            _ => ["proximal", "middle", "distal"],
        }
    }

    /// Short names of the four joints in kinematic order: abduction and flexion of the base joint
    /// (the thesis's Eq. III-54 order, a/a first), then the two flexions.
    pub fn joint_keys(self) -> [&'static str; 4] {
        match self {
            Finger::Thumb => ["cmc_abd", "cmc_flex", "mcp", "ip"],
            _ => ["mcp_abd", "mcp_flex", "pip", "dip"],
        }
    }

    /// Name of the massless link between the two axes of the base joint.
    pub fn connector_name(self) -> String {
        match self {
            Finger::Thumb => "thumb_cmc_link".into(),
            f => format!("{}_mcp_link", f.name()),
        }
    }
}

/// Number of finger joints in a hand.
pub const FINGER_DOF: usize = 20;

/// Index of `finger`'s joint `k` (0..4, kinematic order) in a 20-vector.
pub fn dof_index(finger: Finger, k: usize) -> usize {
    4 * finger.index() + k
}

/// The 20 joint names in joint-vector (and URDF) order.
pub fn joint_names() -> Vec<String> {
    Finger::ALL.iter().flat_map(|f| f.joint_keys().into_iter().map(move |k| format!("{}_{k}", f.name()))).collect()
}

/// Name of a finger's fingertip frame.
pub fn tip_name(finger: Finger) -> String {
    format!("{}_tip", finger.name())
}
