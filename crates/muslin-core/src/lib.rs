//! muslin-core: the simulation engine of muslin, with no I/O.
//!
//! Pipeline (see ARCHITECTURE.md): model → state → forces → integrate →
//! collide → report. Units are SI throughout: metres, kilograms, seconds.

pub mod mesh;
pub mod shapes;

pub use glam::{DQuat, DVec2, DVec3};
pub use mesh::{Aabb, TriMesh};
