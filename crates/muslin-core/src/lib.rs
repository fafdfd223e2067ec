//! muslin-core: the simulation engine of muslin, with no I/O.
//!
//! Pipeline (see ARCHITECTURE.md): model → state → forces → integrate →
//! collide → report. Units are SI throughout: metres, kilograms, seconds.

pub mod assembly;
pub mod cloth;
pub mod collision;
pub mod draft;
pub mod fabric;
pub mod fit;
pub mod forces;
pub mod implicit;
pub mod library;
pub mod measurement;
pub mod mesh;
pub mod model;
pub mod pattern;
pub mod piece;
pub mod placement;
pub mod seam;
pub mod shapes;
pub mod sim;
pub mod solver;
pub mod state;
mod surface_bvh;

pub use cloth::SelfCollision;
pub use collision::grid::GridSpec;
pub use fabric::{Fabric, Friction};
pub use glam::{DQuat, DVec2, DVec3};
pub use mesh::{Aabb, TriMesh};
pub use model::{Model, ModelBuilder, ModelError};
pub use piece::{Contour, Piece, Pins, Placement, Wrap};
pub use sim::{RunReport, SettleCriterion, Simulation};
pub use state::State;
