//! muslin file formats.
//!
//! Solid objects (the surfaces cloth falls on) are read by [`read_solid`] from
//! OBJ, STL, PLY or the method's plain face list into a
//! [`muslin_core::TriMesh`] in metres, +Y up. Simulation outputs are written
//! atomically by [`write_obj`], [`write_ply`] and [`write_atomic`]. See
//! docs/formats.md.

pub mod checkpoint;
pub mod dxf_aama;
pub mod error;
mod facelist;
pub mod garmentcode;
pub mod mesh_out;
mod obj;
pub mod pattern;
mod ply;
pub mod scene;
mod scene_pattern;
pub mod scenes;
pub mod sew;
pub mod solid;
mod stl;
pub mod svg;
mod text;
pub mod validate;

pub use dxf_aama::{parse_dxf_aama, read_dxf_aama};
pub use error::{FormatError, Location};
pub use garmentcode::{parse_garmentcode, read_garmentcode};
pub use mesh_out::{
    write_atomic, write_atomic_bytes, write_obj, write_ply, write_ply_with, PlyEncoding,
};
pub use pattern::{read_pattern, PATTERN_EXTENSIONS};
pub use scene::{parse_scene, read_scene};
pub use solid::{
    read_solid, read_solid_bytes, ImportOptions, ImportReport, LengthUnit, SolidFormat, UpAxis,
    DEFAULT_MAX_TRIANGLES, SOLID_EXTENSIONS,
};
pub use svg::{parse_svg, read_svg};
