//! Room layouts from panoramas: the layout type, fitting from network outputs,
//! file formats, meshes and the field's metrics.
//!
//! Frames: see `CONVENTIONS.md`, "Room layout frame".

pub mod error;
pub mod room;

pub use error::LayoutError;
pub use room::Layout;
