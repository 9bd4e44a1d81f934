//! Real-data checks and the BENCHMARKS.md figures of the primitive parser.
//!
//! `real_chairs_parse` reads `../shared/data/meshes` (skipped when absent,
//! failing under `CI=true`). The `figures_*` tests are `#[ignore]`d: run them
//! with `cargo test --release -p parse3d-primitives --test figures -- --ignored --nocapture`.

// Helpers shared by the tests below unwrap like the tests do.
#![allow(clippy::unwrap_used)]

use std::time::Instant;

use parse3d_cloud::voxel::{GridSpec, voxelize};
use parse3d_core::TriMesh;
use parse3d_core::geometry::Cuboid;
use parse3d_core::mesh::load_mesh;
use parse3d_core::mesh::sampling::sample_surface;
use parse3d_core::testdata::shared_data;
use parse3d_furniture::{FurnitureClass, generate};
use parse3d_primitives::input::points_from_mesh;
use parse3d_primitives::parse::grow::VolumeCounts;
use parse3d_primitives::{ParseParams, metrics, parse};

fn cuboids(r: &parse3d_primitives::ParseResult) -> Vec<Cuboid> {
    r.primitives.iter().map(|p| p.cuboid).collect()
}

const CHAIRS: [&str; 5] = [
    "marching_primitives_chairs/chair1.obj",
    "marching_primitives_chairs/chair2.obj",
    "marching_primitives_chairs/chair3.off",
    "marching_primitives_chairs/chair6.obj",
    "trimesh_chair_model.obj",
];

/// One real chair's parse: name, primitives, parse seconds, IoU at 30³ (the seed's protocol, and both sides
/// voxelised), surface distance.
type ChairRow = (String, usize, f64, [f64; 2], f64);

/// Parses each real chair.
fn parse_chairs() -> Option<Vec<ChairRow>> {
    let dir = shared_data("meshes")?;
    let mut out = Vec::new();
    for name in CHAIRS {
        let mesh = load_mesh(&dir.join(name)).unwrap();
        let t = Instant::now();
        let shape = points_from_mesh(&mesh).unwrap();
        let r = parse(&shape.points, &ParseParams::default()).unwrap();
        let secs = t.elapsed().as_secs_f64();
        let c = cuboids(&r);
        let iou = [metrics::iou(&c, &mesh).unwrap(), metrics::iou_voxelised(&c, &mesh).unwrap()];
        let d = metrics::surface_to_surface(&c, &mesh).unwrap().normalised;
        out.push((name.to_string(), c.len(), secs, iou, d));
    }
    Some(out)
}

#[test]
fn real_chairs_parse() {
    let Some(rows) = parse_chairs() else { return };
    for (name, n, _, iou, d) in &rows {
        assert!(*n >= 2, "{name}: {n} primitives");
        assert!(iou[0] > 0.4 && iou[1] > 0.45, "{name}: IoU {iou:?}");
        assert!(*d < 0.1, "{name}: surface distance {d}");
    }
    // BENCHMARKS.md (session 31): 0.603 by the seed's protocol, 0.584 both voxelised, with the default seed.
    let mean = |k: usize| rows.iter().map(|r| r.3[k]).sum::<f64>() / rows.len() as f64;
    assert!(mean(0) > 0.55 && mean(1) > 0.55, "mean IoU {} / {}", mean(0), mean(1));
}

#[test]
#[ignore = "figures for BENCHMARKS.md"]
fn figures_real_chairs() {
    let Some(rows) = parse_chairs() else { return };
    for (name, n, secs, iou, d) in rows {
        println!("| {name} | {n} | {secs:.3} | {:.3} | {:.3} | {d:.4} |", iou[0], iou[1]);
    }
}

/// Least fill by the solid of the box over a group of parts that [`solid_part_count`] merges.
const SOLID_GROUP_FILL: f64 = 0.9;

/// How many of a model's parts its solid shows: the parts are merged, the best-filled pair first, while the
/// axis-aligned box over a group's parts is at least [`SOLID_GROUP_FILL`] full of the mesh's solid voxels at
/// 30³ (shelves inside a closed cabinet, doors flush with its front, cushions side by side merge; a chair's legs
/// and its seat, or slats with gaps between them, do not).
fn solid_part_count(parts: &[Cuboid], mesh: &TriMesh) -> usize {
    let spec = GridSpec::around_mesh(mesh, metrics::IOU_RESOLUTION).unwrap();
    let counts = VolumeCounts::new(spec.dims, &voxelize(mesh, &spec, true).unwrap().occupied);
    let bounds = |group: &[usize]| {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for c in group.iter().flat_map(|&i| parts[i].corners()) {
            for a in 0..3 {
                lo[a] = lo[a].min(c[a]);
                hi[a] = hi[a].max(c[a]);
            }
        }
        // The voxels the box touches, as half-open indices.
        let idx = |v: f64, a: usize| ((v - spec.origin[a]) / spec.voxel_size[a]).clamp(0.0, spec.dims[a] as f64);
        let lo: [usize; 3] = std::array::from_fn(|a| idx(lo[a], a).floor() as usize);
        let hi: [usize; 3] = std::array::from_fn(|a| (idx(hi[a], a).ceil() as usize).max(lo[a] + 1).min(spec.dims[a]));
        (lo, hi)
    };
    let fill = |group: &[usize]| {
        let (lo, hi) = bounds(group);
        let volume: usize = (0..3).map(|a| hi[a] - lo[a]).product();
        f64::from(counts.count(lo, hi)) / volume.max(1) as f64
    };
    let mut groups: Vec<Vec<usize>> = (0..parts.len()).map(|i| vec![i]).collect();
    loop {
        let mut best: Option<(f64, usize, usize)> = None;
        for a in 0..groups.len() {
            for b in a + 1..groups.len() {
                let joined: Vec<usize> = groups[a].iter().chain(&groups[b]).copied().collect();
                let f = fill(&joined);
                if f >= SOLID_GROUP_FILL && best.is_none_or(|(g, _, _)| f > g) {
                    best = Some((f, a, b));
                }
            }
        }
        let Some((_, a, b)) = best else { return groups.len() };
        let merged = groups.remove(b);
        groups[a].extend(merged);
    }
}

#[test]
#[ignore = "figures for BENCHMARKS.md"]
fn figures_procedural_furniture() {
    let (mut within, mut within_solid, mut total) = (0, 0, 0);
    // Mean IoU of the parse and of the generator's own parts, by the seed's protocol and both sides voxelised.
    let (mut parse_iou, mut truth_iou, mut layered_iou) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    let layered = ParseParams { max_primitives: 24, tighten_to_layers: true, ..ParseParams::default() };
    for class in FurnitureClass::ALL {
        for seed in 1000..1005u64 {
            let f = generate(class, seed);
            let mesh = f.mesh();
            let shape = points_from_mesh(&mesh).unwrap();
            let t = Instant::now();
            let r = parse(&shape.points, &ParseParams { max_primitives: 24, ..ParseParams::default() }).unwrap();
            let secs = t.elapsed().as_secs_f64();
            let parts: Vec<Cuboid> = f.parts.iter().map(|p| p.cuboid).collect();
            let scores = |c: &[Cuboid]| [metrics::iou(c, &mesh).unwrap(), metrics::iou_voxelised(c, &mesh).unwrap()];
            let (iou, truth) = (scores(&cuboids(&r)), scores(&parts));
            let with_layers = scores(&cuboids(&parse(&shape.points, &layered).unwrap()));
            let ok = r.primitives.len().abs_diff(f.parts.len()) <= 1;
            within += usize::from(ok);
            let shown = solid_part_count(&parts, &mesh);
            within_solid += usize::from(r.primitives.len().abs_diff(shown) <= 1);
            total += 1;
            for k in 0..2 {
                parse_iou[k] += iou[k];
                truth_iou[k] += truth[k];
                layered_iou[k] += with_layers[k];
            }
            println!(
                "{} {seed}: parts {} ({shown} in the solid) primitives {} IoU {:.3} (both voxelised {:.3}; the parts themselves {:.3} / {:.3}) \
                 {secs:.3} s",
                class.name(),
                f.parts.len(),
                r.primitives.len(),
                iou[0],
                iou[1],
                truth[0],
                truth[1]
            );
        }
    }
    let n = total as f64;
    println!(
        "part count within ±1: {within}/{total} ({within_solid}/{total} of the parts the solid shows); mean IoU {:.3}, both voxelised {:.3}; the parts themselves {:.3} / {:.3}",
        parse_iou[0] / n,
        parse_iou[1] / n,
        truth_iou[0] / n,
        truth_iou[1] / n
    );
    println!("with tighten_to_layers: mean IoU {:.3}, both voxelised {:.3}", layered_iou[0] / n, layered_iou[1] / n);
}

#[test]
#[ignore = "figures for BENCHMARKS.md"]
fn figures_time_vs_points() {
    let mesh = generate(FurnitureClass::Chair, 1000).mesh();
    for n in [1_000, 10_000, 100_000] {
        let pts = sample_surface(&mesh, n, 1).unwrap().points;
        let t = Instant::now();
        let r = parse(&pts, &ParseParams::default()).unwrap();
        println!("{n} points: {:.3} s, {} primitives", t.elapsed().as_secs_f64(), r.primitives.len());
    }
}

/// The superquadrics of a Marching-Primitives reference file: rows of
/// `eps1 eps2 ax ay az euler_z euler_y euler_x tx ty tz`.
fn read_superquadrics(text: &str) -> Vec<[f64; 11]> {
    text.lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            std::array::from_fn(|i| v[i])
        })
        .collect()
}

/// Whether `p` is inside superquadric `s` (rotation `Rz·Ry·Rx` of its ZYX Euler angles).
fn inside_superquadric(s: &[f64; 11], p: [f64; 3]) -> bool {
    let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), s[5])
        * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), s[6])
        * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), s[7]);
    let l = r.inverse() * nalgebra::Vector3::new(p[0] - s[8], p[1] - s[9], p[2] - s[10]);
    let (e1, e2) = (s[0].max(1e-3), s[1].max(1e-3));
    let xy = (l[0] / s[2]).abs().powf(2.0 / e2) + (l[1] / s[3]).abs().powf(2.0 / e2);
    xy.powf(e2 / e1) + (l[2] / s[4]).abs().powf(2.0 / e1) <= 1.0
}

#[test]
#[ignore = "figures for BENCHMARKS.md"]
fn figures_reference_fits() {
    let (Some(meshes), Some(fits)) = (shared_data("meshes"), shared_data("primitives/reference_fits")) else { return };
    for (chair, file) in [("chair2.obj", "mps_python_chair2_res64.txt"), ("chair6.obj", "mps_python_chair6_res100.txt")]
    {
        let mesh = load_mesh(&meshes.join("marching_primitives_chairs").join(chair)).unwrap();
        // The reference frame: the bounding box centred, its longest side scaled to 1.6.
        let (lo, hi) = mesh.bounds().unwrap();
        let longest = (0..3).map(|a| f64::from(hi[a] - lo[a])).fold(0.0, f64::max);
        let s = 1.6 / longest;
        let c: [f64; 3] = std::array::from_fn(|a| 0.5 * f64::from(lo[a] + hi[a]));
        let m = nalgebra::Matrix4::new(
            s,
            0.0,
            0.0,
            -s * c[0],
            0.0,
            s,
            0.0,
            -s * c[1],
            0.0,
            0.0,
            s,
            -s * c[2],
            0.0,
            0.0,
            0.0,
            1.0,
        );
        let norm = parse3d_core::mesh::transform::transformed(&mesh, &m).unwrap();
        let sq = read_superquadrics(&std::fs::read_to_string(fits.join(file)).unwrap());
        let mps = metrics::inside_iou(|p| sq.iter().any(|q| inside_superquadric(q, p)), &norm).unwrap();
        let swapped =
            metrics::inside_iou(|p| sq.iter().any(|q| inside_superquadric(q, [p[2], p[1], p[0]])), &norm).unwrap();
        let t = Instant::now();
        let r = parse(&points_from_mesh(&norm).unwrap().points, &ParseParams::default()).unwrap();
        let secs = t.elapsed().as_secs_f64();
        let ours = metrics::iou(&cuboids(&r), &norm).unwrap();
        println!(
            "| {chair} | {} | {mps:.3} (x/z swapped: {swapped:.3}) | {} | {ours:.3} | {secs:.3} |",
            sq.len(),
            r.primitives.len()
        );
    }
}

/// The IoU of two solids given by inside tests, on a `n³` grid over the box `lo..hi`.
fn solid_iou(a: impl Fn([f64; 3]) -> bool, b: impl Fn([f64; 3]) -> bool, lo: [f64; 3], hi: [f64; 3], n: usize) -> f64 {
    let (mut both, mut either) = (0usize, 0usize);
    for i in 0..n * n * n {
        let t = [(i / (n * n)) as f64, (i / n % n) as f64, (i % n) as f64];
        let p: [f64; 3] = std::array::from_fn(|k| lo[k] + (t[k] + 0.5) / n as f64 * (hi[k] - lo[k]));
        let (x, y) = (a(p), b(p));
        both += usize::from(x && y);
        either += usize::from(x || y);
    }
    both as f64 / either.max(1) as f64
}

#[test]
#[ignore = "figures for BENCHMARKS.md"]
fn figures_ems_single_superquadric() {
    let (Some(clouds), Some(fits)) =
        (shared_data("pointclouds/ems_single_superquadric"), shared_data("primitives/reference_fits"))
    else {
        return;
    };
    let text = std::fs::read_to_string(fits.join("ems_single_superquadric_fits.txt")).unwrap();
    println!("| cloud | points | EMS ms | ours ms | IoU(cuboid, EMS superquadric) | cloud inside: EMS / ours |");
    for line in text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let sq: [f64; 11] = std::array::from_fn(|i| f[3 + i].parse().unwrap());
        let pts = parse3d_cloud::io::load_points(&clouds.join(f[0])).unwrap();
        let res = std::env::var("EMS_RES").ok().and_then(|v| v.parse().ok()).unwrap_or(40);
        let fill = std::env::var("EMS_FILL").is_ok_and(|v| v == "1");
        let params = ParseParams { max_primitives: 1, resolution: res, fill_enclosed: fill, ..ParseParams::default() };
        let mut times = Vec::new();
        let mut r = None;
        for _ in 0..5 {
            let t = Instant::now();
            r = Some(parse(&pts, &params).unwrap());
            times.push(t.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        let Some(c) = r.unwrap().primitives.first().map(|p| p.cuboid) else {
            println!("| {} | {} | {} | {:.1} | no cuboid | |", f[0], pts.len(), f[2], 1e3 * times[2]);
            continue;
        };
        // A box holding the cloud, the cuboid and the superquadric's own box.
        let (mut lo, mut hi) = c.aabb();
        for p in &pts {
            for k in 0..3 {
                lo[k] = lo[k].min(f64::from(p[k]));
                hi[k] = hi[k].max(f64::from(p[k]));
            }
        }
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), sq[5])
            * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), sq[6])
            * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), sq[7]);
        for k in 0..3 {
            let e: f64 = (0..3).map(|j| r[(k, j)].abs() * sq[2 + j]).sum();
            lo[k] = lo[k].min(sq[8 + k] - e);
            hi[k] = hi[k].max(sq[8 + k] + e);
        }
        let iou = solid_iou(|p| c.contains(p, 0.0), |p| inside_superquadric(&sq, p), lo, hi, 96);
        let inside = |g: &dyn Fn([f64; 3]) -> bool| {
            pts.iter().filter(|p| g([f64::from(p[0]), f64::from(p[1]), f64::from(p[2])])).count() as f64
                / pts.len() as f64
        };
        // Points on the surface count as inside within 2 % of the shape's scale.
        let tol = 0.02 * (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        let ems_in = inside(&|p| {
            let scaled =
                [sq[0], sq[1], sq[2] + tol, sq[3] + tol, sq[4] + tol, sq[5], sq[6], sq[7], sq[8], sq[9], sq[10]];
            inside_superquadric(&scaled, p)
        });
        let ours_in = inside(&|p| c.contains(p, tol));
        println!(
            "| {} | {} | {} | {:.1} | {iou:.3} | {ems_in:.3} / {ours_in:.3} |",
            f[0],
            pts.len(),
            f[2],
            1e3 * times[2]
        );
    }
}
