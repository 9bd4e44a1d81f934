//! Scenes from meshes and sensors: depth rendering of triangle meshes into
//! pinhole and equirectangular cameras ([`render`](mod@render)), RGB-D decoding and
//! back-projection ([`rgbd`]), synthetic RGB-D scenes with ground truth
//! ([`synth`]), normals of organised depth ([`depth_normals`]), the scene frame
//! of an RGB-D frame ([`frame`]: gravity, Manhattan axes, floor), its layout
//! plane proposals ([`layout_planes`]), CAD alignment ([`align`]), the region
//! classifier's crops and the Eq. 4.4 score ([`classify`]), scene
//! composition ([`compose`]), object region proposals ([`proposals`]), the
//! whole parse and its files ([`pipeline`]),
//! and the evaluation of a parsed scene against ground truth with the seed's
//! measures ([`eval`]).
//!
//! Frames and units are those of `CONVENTIONS.md` ("Pinhole camera",
//! "Panorama (equirectangular) frame", "Meshes").

pub mod align;
pub mod classify;
pub mod compose;
pub mod depth_normals;
pub mod error;
pub mod eval;
mod folder;
pub mod frame;
pub mod layout_planes;
pub mod library;
pub mod pipeline;
pub mod proposals;
pub mod render;
pub mod rgbd;
pub mod synth;

pub use error::SceneError;
pub use render::{
    Camera, CameraJson, DepthMaps, EquirectView, NO_HIT, PinholeView, RenderOptions, render, render_depth,
};
