//! Shape primitives: an object abstracted into a few oriented cuboids by the
//! unsupervised parser of the seed's chapter 6 (3D-PRNN, Zou et al.,
//! ICCV 2017: Eq. 6.1–6.2, Algorithm 6.2), and the metrics of its Section
//! 6.4.3.
//!
//! - [`field`]: the truncated Gaussian-field energy of one cuboid and its
//!   analytic gradient; [`optimise`]: the L-BFGS stages (f64);
//! - [`grid`]: the shape `Q` and the negative shape `Q⁻` on the working grid;
//! - [`parse()`]: sequential parsing with random restarts, refinement and
//!   symmetry ([`parse::symmetry`]);
//! - [`input`]: points from a mesh (solid voxels, or its surface when it has
//!   no volume) or a cloud file; [`output`]: `primitives.json`,
//!   `primitives.glb` and the per-point assignment;
//! - [`metrics`]: 3D IoU at 30³ and the surface-to-surface distance.
//!
//! Cuboids follow CONVENTIONS.md, "Oriented cuboids". Points are `f32`, the
//! optimiser works in `f64`.
//!
//! ```
//! use parse3d_primitives::{ParseParams, parse};
//! // Two slabs three points thick: a seat and a back.
//! let mut pts = Vec::new();
//! for i in 0..30 { for j in 0..30 { for k in 0..3 {
//!     let (a, b, c) = (i as f32 * 0.02, j as f32 * 0.02, k as f32 * 0.02);
//!     pts.push([a, b, c]);
//!     pts.push([a, 0.6 + c, b]);
//! } } }
//! let result = parse(&pts, &ParseParams { max_primitives: 4, ..ParseParams::default() }).unwrap();
//! assert!(!result.primitives.is_empty() && result.coverage > 0.5);
//! ```

pub mod error;
pub mod field;
pub mod grid;
pub mod input;
pub mod metrics;
pub mod optimise;
pub mod output;
pub mod parse;
pub mod prnn;
pub mod torch7;

pub use error::PrimitivesError;
pub use parse::{ParseParams, ParseResult, Primitive, parse};
