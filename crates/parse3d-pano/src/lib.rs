//! Equirectangular panorama geometry: pixel/ray conversions, rotation,
//! perspective and cubemap views, line segments, Manhattan vanishing
//! directions, alignment, the level frame, line maps, and a synthetic-room generator.
//!
//! Frames and signs: see `CONVENTIONS.md`, "Panorama (equirectangular) frame".

pub mod align;
pub mod cubemap;
pub mod error;
pub mod level;
pub mod linemap;
pub mod lines;
pub mod perspective;
pub mod rotate;
pub mod sample;
pub mod synth;
pub mod vanishing;

pub use error::PanoError;
pub use parse3d_core::equirect as coords;
