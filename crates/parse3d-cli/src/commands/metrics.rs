//! `parse3d metrics`: Chamfer distances, F-score and EMD between two clouds.

use std::path::PathBuf;

use parse3d_cloud::emd::emd_exact;
use parse3d_cloud::io::load_points;
use parse3d_cloud::metrics::chamfer_and_fscore;

/// Arguments of `parse3d metrics`.
#[derive(clap::Args)]
pub struct Args {
    /// The predicted cloud (.ply, .obj, .off, .xyz, .txt, .pts).
    pub a: PathBuf,
    /// The reference cloud (same formats).
    pub b: PathBuf,
    /// F-score distance threshold, in the clouds' units (metres).
    #[arg(long, default_value_t = 0.01)]
    pub tau: f32,
    /// Also compute the exact earth mover's distance (the clouds must have equal sizes).
    #[arg(long)]
    pub emd: bool,
    /// Print the result as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `parse3d metrics`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let a = load_points(&args.a)?;
    let b = load_points(&args.b)?;
    let (c, f) = chamfer_and_fscore(&a, &b, args.tau)?;
    let emd = if args.emd { Some(emd_exact(&a, &b)?.mean_distance) } else { None };
    if args.json {
        let v = serde_json::json!({
            "points": [a.len(), b.len()],
            "chamfer_l2": c.l2,
            "chamfer_squared": c.squared,
            "a_to_b": c.a_to_b,
            "b_to_a": c.b_to_a,
            "tau": args.tau,
            "precision": f.precision,
            "recall": f.recall,
            "fscore": f.fscore,
            "emd": emd,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!("points: {} / {}", a.len(), b.len());
        println!("chamfer_l2 (sum of mean distances): {:.6}", c.l2);
        println!("  a_to_b {:.6}, b_to_a {:.6}", c.a_to_b, c.b_to_a);
        println!("chamfer_squared (sum of mean squared distances): {:.6e}", c.squared);
        println!("fscore@{}: {:.4} (precision {:.4}, recall {:.4})", args.tau, f.fscore, f.precision, f.recall);
        if let Some(e) = emd {
            println!("emd (mean matched distance): {e:.6}");
        }
    }
    Ok(())
}
