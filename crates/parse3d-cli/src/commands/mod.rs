//! The subcommands, one module each.

use clap::Subcommand;

pub mod icp;
pub mod metrics;
pub mod synth;

/// Every subcommand of `parse3d`.
#[derive(Subcommand)]
pub enum Command {
    /// Rigidly align one point cloud to another (ICP) and print `dst_from_src`.
    Icp(icp::Args),
    /// Chamfer distances, F-score and (optionally) EMD between two point clouds.
    Metrics(metrics::Args),
    /// Render a random synthetic Manhattan room panorama with its ground truth (label_cor, JSON).
    SynthRoom(synth::Args),
}

/// Runs one subcommand.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Icp(args) => icp::run(args),
        Command::Metrics(args) => metrics::run(args),
        Command::SynthRoom(args) => synth::run(args),
    }
}
