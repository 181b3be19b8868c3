//! Collision detection (thesis §IV.2): bounding volumes and hierarchies, the broad phase, signed
//! distances, rigid contact manifolds, and the pad-node narrow phase.

pub mod broad;
pub mod bvh;
pub mod mesh_io;
pub mod mesh_shape;
pub mod narrow;
pub mod rigid;
pub mod sdf;
mod stack;
pub mod trimesh;
pub mod tritri;
pub mod volumes;

pub use bvh::{Bvh, Volume};
pub use mesh_shape::{MeshShape, MeshShapeError};
pub use sdf::{half_space, signed_distance, signed_distance_placed, tangents};
pub use volumes::{enclosing_ball, Aabb, Ball};
