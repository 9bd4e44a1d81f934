//! `parse3d scene`: the complete 3D scene of RGB-D frames — layout planes and
//! aligned CAD models (see `parse3d_scene::pipeline` and its `output`).
//!
//! Inputs: one frame (`COLOR DEPTH`), two folders of frames paired by file
//! stem (or by sorted order when the stems differ but the counts agree), or
//! scene folders as `parse3d synth-scene` writes them (`SCENES`, no DEPTH:
//! one folder holding `color.png`, `depth.png`, `camera.json`, or a folder of
//! them). Several frames get a progress bar, one output folder each, and a
//! bad frame is reported and skipped.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use parse3d_infer::contract::region_class::RegionClassModel;
use parse3d_infer::session::SessionOptions;
use parse3d_scene::classify::RegionClassifier;
use parse3d_scene::library::index::LibraryIndex;
use parse3d_scene::library::{Library, LibraryOptions, LibraryUnits, UpAxis};
use parse3d_scene::pipeline::{DepthSource, FrameFiles, SceneParams, parse_frame_files_classified};
use parse3d_scene::rgbd::DepthEncoding;

use crate::exit::{PartialFailure, one_line};

/// Arguments of `parse3d scene`.
#[derive(clap::Args)]
pub struct Args {
    /// The colour image (.png, .jpg, .ppm), a folder of them, or scene folders (then no DEPTH).
    pub color: PathBuf,
    /// The depth image (16-bit PNG, NYU's raw PGM, or .npy metres), or a folder of them.
    pub depth: Option<PathBuf>,
    /// The camera: parse3d's camera JSON (fx, fy, cx, cy, width, height, optional world_from_camera)
    /// or an Open3D PinholeCameraIntrinsic file. Required unless the inputs are scene folders.
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// How depth is stored: nyu, sun, tum, mm (default), npy (float metres), or scale:<metres per unit>.
    #[arg(long, default_value = "mm")]
    pub depth_format: String,
    /// Object regions: an instance mask (8- or 16-bit PNG or .npy, 0 = none), or a folder of them
    /// paired with the frames by stem. With scene folders, `instances` uses each folder's instances.png.
    /// Without: automatic region proposals.
    #[arg(long)]
    pub regions: Option<PathBuf>,
    /// The model library DIR/<class>/<name>.{obj,off,ply,glb}; default: procedural furniture, 3 per class.
    #[arg(long)]
    pub library: Option<PathBuf>,
    /// The library files' up axis.
    #[arg(long, value_parser = ["z", "y"], default_value = "z")]
    pub library_up: String,
    /// The library files' units: `m` keeps each model's own size; `any` scales it to the region.
    #[arg(long, value_parser = ["m", "any"], default_value = "any")]
    pub library_units: String,
    /// A region classifier (ONNX, contract `region-class`, e.g. assets/models/region-class.onnx): candidates
    /// come from its most probable classes and are ranked by Eq. 4.4. Without: E = E_fit, every class.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// The output folder (with several frames: a folder of <name>/ folders).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print one JSON object on stdout (per frame: name, output folder, objects and classes, regions, the
    /// fraction of the valid depth explained, stage times) instead of one line per frame.
    #[arg(long)]
    pub json: bool,
}

/// One frame: its name and files.
struct Frame {
    name: String,
    files: FrameFiles,
}

/// Runs `parse3d scene`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let frames = frames(&args)?;
    let depth = if args.depth_format == "npy" {
        DepthSource::NpyMetres
    } else {
        DepthSource::Encoded(DepthEncoding::parse(&args.depth_format)?)
    };
    let library = read_library(&args)?;
    let index = LibraryIndex::new(&library)?;
    let params = SceneParams::default();
    let mut classifier = match &args.model {
        Some(path) => Some(
            RegionClassModel::load(path, &SessionOptions::default())
                .context("--model: loading the region classifier")?,
        ),
        None => None,
    };
    let single = frames.len() == 1 && args.depth.as_ref().is_some_and(|d| d.is_file());
    let bar = if frames.len() > 1 { ProgressBar::new(frames.len() as u64) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {elapsed_precise} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut failed = 0;
    let mut last_error = None;
    let mut records = Vec::new();
    for f in &frames {
        let out = if single { args.output.clone() } else { args.output.join(&f.name) };
        let c = classifier.as_mut().map(|c| c as &mut dyn RegionClassifier);
        match one_frame(f, depth, &index, &params, &out, c) {
            Ok((line, record)) => {
                if args.json {
                    records.push(record);
                } else {
                    bar.suspend(|| println!("{line}"));
                }
            }
            Err(e) => {
                failed += 1;
                if !single {
                    bar.suspend(|| eprintln!("parse3d: error: {}: {}", f.name, one_line(&e)));
                }
                last_error = Some(e);
            }
        }
        bar.set_message(f.name.clone());
        bar.inc(1);
    }
    bar.finish_and_clear();
    let (n, out) = (frames.len(), args.output.display());
    if args.json {
        println!("{}", serde_json::json!({"frames": records, "done": n - failed, "failed": failed}));
    }
    match last_error {
        Some(e) if single => Err(e),
        Some(_) if failed == n => bail!("all {n} frames failed (see above)"),
        Some(_) => Err(PartialFailure(format!(
            "{failed} of {n} frames failed (see above); the other {} written to {out}",
            n - failed
        ))
        .into()),
        None => {
            if n > 1 {
                eprintln!("parse3d: {n} of {n} frames done, written to {out}");
            }
            Ok(())
        }
    }
}

/// Parses one frame and writes its folder; returns the summary line and its JSON record.
fn one_frame(
    f: &Frame,
    depth: DepthSource,
    index: &LibraryIndex<'_>,
    params: &SceneParams,
    out: &Path,
    classifier: Option<&mut dyn RegionClassifier>,
) -> anyhow::Result<(String, serde_json::Value)> {
    let report = parse_frame_files_classified(&f.files, depth, index, params, out, classifier)?;
    let t = report.times;
    let line = format!(
        "{}: {} objects ({}), {} of {} regions aligned, {:.1} % of the valid depth explained within 10 %, \
         {:.2} s (frame {:.2}, proposals {:.2}, align {:.2}, compose {:.2})",
        out.display(),
        report.classes.len(),
        report.classes.join(", "),
        report.regions_aligned,
        report.regions,
        100.0 * report.explained_fraction,
        report.seconds(),
        t.frame_layout_s,
        t.proposals_s,
        t.align_s,
        t.compose_s
    );
    Ok((line, report.to_json(&f.name, out)))
}

/// The library of `--library`, or the procedural default.
fn read_library(args: &Args) -> anyhow::Result<Library> {
    let Some(dir) = &args.library else { return Ok(Library::procedural(3, 0)?) };
    let options = LibraryOptions {
        up: if args.library_up == "y" { UpAxis::Y } else { UpAxis::Z },
        units: if args.library_units == "m" { LibraryUnits::Metres } else { LibraryUnits::Any },
    };
    let lib = Library::read_with(dir, &options)?;
    for s in &lib.skipped {
        eprintln!("parse3d: warning: {}: skipped: {}", s.path.display(), s.reason);
    }
    Ok(lib)
}

/// The frames the arguments name (see the module docs).
fn frames(args: &Args) -> anyhow::Result<Vec<Frame>> {
    let Some(depth) = &args.depth else { return scene_folders(args) };
    let Some(camera) = &args.camera else { bail!("--camera is required with COLOR DEPTH (a camera JSON file)") };
    if args.color.is_file() {
        let name = stem(&args.color);
        let files = FrameFiles {
            color: args.color.clone(),
            depth: depth.clone(),
            camera: camera.clone(),
            regions: args.regions.clone(),
        };
        return Ok(vec![Frame { name, files }]);
    }
    let colors = files(&args.color)?;
    let depths = files(depth)?;
    let depths = paired(&colors, &depths, "depth")?;
    let regions = match &args.regions {
        Some(r) if r.is_dir() => paired(&colors, &files(r)?, "region")?.into_iter().map(Some).collect(),
        other => vec![other.clone(); colors.len()],
    };
    Ok(colors
        .into_iter()
        .zip(depths)
        .zip(regions)
        .map(|((c, d), r)| Frame {
            name: stem(&c),
            files: FrameFiles { color: c, depth: d, camera: camera.clone(), regions: r },
        })
        .collect())
}

/// Scene folders: `args.color` is one (holds camera.json) or holds them.
fn scene_folders(args: &Args) -> anyhow::Result<Vec<Frame>> {
    let root = &args.color;
    let mut dirs: Vec<PathBuf> = if root.join("camera.json").is_file() {
        vec![root.clone()]
    } else {
        let entries = std::fs::read_dir(root).with_context(|| format!("{}: cannot list the folder", root.display()))?;
        entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.join("camera.json").is_file()).collect()
    };
    dirs.sort();
    if dirs.is_empty() {
        bail!("{}: expected a scene folder (color.png, depth.png, camera.json) or a folder of them", root.display());
    }
    let regions = |d: &Path| match &args.regions {
        Some(r) if r.as_os_str() == "instances" => Some(d.join("instances.png")),
        Some(r) => Some(r.clone()),
        None => None,
    };
    Ok(dirs
        .iter()
        .map(|d| Frame {
            name: d.file_name().map_or_else(|| "scene".into(), |n| n.to_string_lossy().into_owned()),
            files: FrameFiles {
                camera: args.camera.clone().unwrap_or_else(|| d.join("camera.json")),
                regions: regions(d),
                ..FrameFiles::of_scene_folder(d, false)
            },
        })
        .collect())
}

fn stem(p: &Path) -> String {
    p.file_stem().map_or_else(|| "frame".into(), |s| s.to_string_lossy().into_owned())
}

/// The files of a folder, sorted (hidden files skipped).
fn files(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir).with_context(|| format!("{}: cannot list the folder", dir.display()))?;
    let mut out: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && !p.file_name().is_some_and(|n| n.to_string_lossy().starts_with('.')))
        .collect();
    out.sort();
    if out.is_empty() {
        bail!("{}: the folder holds no file", dir.display());
    }
    Ok(out)
}

/// `others` matched to `colors` by stem, or by order when no stem matches and the counts agree.
fn paired(colors: &[PathBuf], others: &[PathBuf], what: &str) -> anyhow::Result<Vec<PathBuf>> {
    let by_stem: Option<Vec<PathBuf>> =
        colors.iter().map(|c| others.iter().find(|o| stem(o) == stem(c)).cloned()).collect();
    match by_stem {
        Some(v) => Ok(v),
        None if others.len() == colors.len() => Ok(others.to_vec()),
        None => bail!(
            "{} colour images and {} {what} files, and their names do not pair up by stem",
            colors.len(),
            others.len()
        ),
    }
}
