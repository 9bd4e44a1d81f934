//! The subcommands, one module each.

use clap::Subcommand;

/// Every subcommand of `parse3d`.
#[derive(Subcommand)]
pub enum Command {}

/// Runs one subcommand.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {}
}
