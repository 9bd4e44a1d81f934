//! The subcommands, one module each.

use clap::Subcommand;

pub mod icp;
pub mod inspect;
pub mod layout;
pub mod metrics;
pub mod synth;

/// Every subcommand of `parse3d`.
#[derive(Subcommand)]
pub enum Command {
    /// Rigidly align one point cloud to another (ICP) and print `dst_from_src`.
    Icp(icp::Args),
    /// Show an ONNX model's inputs, outputs and metadata, and which model contract it fits.
    Inspect(inspect::Args),
    /// Room layouts of panoramas with a layout network: aligned.png, layout.json, layout.glb, overlay.png per image.
    Layout(layout::Args),
    /// Chamfer distances, F-score and (optionally) EMD between two point clouds.
    Metrics(metrics::Args),
    /// Render a random synthetic Manhattan room panorama with its ground truth (label_cor, JSON).
    SynthRoom(synth::Args),
}

/// Runs one subcommand.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Icp(args) => icp::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Layout(args) => layout::run(args),
        Command::Metrics(args) => metrics::run(args),
        Command::SynthRoom(args) => synth::run(args),
    }
}
