//! The `parse3d` command-line tool: a thin layer over the parse3d library crates.
//!
//! Each subcommand lives in its own module under `commands/`; this file only
//! parses arguments and turns any error into one line on stderr and a
//! non-zero exit status (`exit`: 1 failure, 2 usage, 3 a batch that partly failed).

// The doc comments of the argument structs are clap's `--help` text, written for a terminal (`[W]`, `<stem>`),
// not rustdoc markup.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

mod batch;
mod commands;
mod exit;
mod inputs;

use clap::Parser;

/// parse3d: 3D parsing of indoor scenes from a single image.
#[derive(Parser)]
#[command(name = "parse3d", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: commands::Command,
}

fn main() {
    let cli = Cli::parse();
    if let Err(err) = commands::run(cli.command) {
        let msg = exit::one_line(&err);
        eprintln!("parse3d: error: {msg}");
        std::process::exit(exit::status_of(&err));
    }
}
