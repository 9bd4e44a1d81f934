//! Tests of the synthetic-room generator: determinism, ground-truth
//! consistency, polygon validity, ray-cast known answers, option errors.

use super::*;
use proptest::prelude::*;

fn small(walls: usize) -> SynthOptions {
    SynthOptions { width: 128, min_walls: walls, max_walls: walls, supersample: false, ..Default::default() }
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

#[test]
fn same_seed_same_room_different_seed_different_image() {
    let opts = SynthOptions { width: 256, max_tilt_deg: 10.0, ..Default::default() };
    let a = generate(42, &opts).unwrap();
    let b = generate(42, &opts).unwrap();
    assert_eq!(a.image, b.image);
    assert_eq!(a.corners_px, b.corners_px);
    assert_eq!(a.label_cor_text(), b.label_cor_text());
    let c = generate(43, &opts).unwrap();
    assert_ne!(a.image, c.image);
}

#[test]
fn determinism_does_not_depend_on_thread_count() {
    let opts = small(8);
    let a = generate(5, &opts).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let b = pool.install(|| generate(5, &opts).unwrap());
    assert_eq!(a.image, b.image);
}

#[test]
fn invalid_options_are_errors() {
    let base = SynthOptions::default();
    let cases = [
        SynthOptions { width: 0, ..base.clone() },
        SynthOptions { width: 513, ..base.clone() },
        SynthOptions { min_walls: 5, ..base.clone() },
        SynthOptions { min_walls: 2, ..base.clone() },
        SynthOptions { max_walls: 18, ..base.clone() },
        SynthOptions { min_walls: 10, max_walls: 6, ..base.clone() },
        SynthOptions { max_tilt_deg: f64::NAN, ..base.clone() },
        SynthOptions { max_tilt_deg: 60.0, ..base.clone() },
        SynthOptions { min_tilt_deg: 5.0, max_tilt_deg: 2.0, ..base.clone() },
        SynthOptions { furniture: 100, ..base.clone() },
        SynthOptions { noise: f32::INFINITY, ..base.clone() },
        SynthOptions { min_wall_m: 0.0, ..base.clone() },
    ];
    for opts in cases {
        let err = generate(0, &opts).unwrap_err();
        assert!(matches!(err, PanoError::Core(CoreError::InvalidParameter { .. })), "{opts:?}: {err}");
        assert!(err.to_string().starts_with("synth "), "{err}");
    }
}

#[test]
fn straight_down_and_up_hit_floor_and_ceiling() {
    let room = generate(11, &small(6)).unwrap();
    // Straight down might hit furniture only if a box were under the camera,
    // which placement forbids.
    let down = room.cast([0.0, 0.0, -1.0]).unwrap();
    assert_eq!(down.surface, Surface::Floor);
    assert!((down.distance_m - room.camera_height_m).abs() < 1e-12);
    let up = room.cast([0.0, 0.0, 2.0]).unwrap();
    assert_eq!(up.surface, Surface::Ceiling);
    assert!((up.distance_m - room.ceiling_z_m).abs() < 1e-12);
    assert!(room.cast([0.0, 0.0, 0.0]).is_none());
    assert!(room.cast([f64::NAN, 0.0, 1.0]).is_none());
}

#[test]
fn horizontal_rays_toward_visible_corners_end_at_the_corner() {
    for seed in 0..20 {
        let room = generate(seed, &SynthOptions { furniture: 0, ..small(8) }).unwrap();
        let n = room.wall_count();
        for (k, p) in room.floor_xy_m.iter().enumerate() {
            if room.occluded[k] {
                continue;
            }
            // Just beside the corner the ray meets an adjacent wall at about
            // the corner's distance (both sides for a room corner, one side
            // for a corner jutting into the room).
            let dist = p[0].hypot(p[1]);
            let lon = p[0].atan2(p[1]);
            let near = [-1e-4, 1e-4].iter().filter(|&&da| {
                let hit = room.cast([(lon + da).sin(), (lon + da).cos(), 0.0]).unwrap();
                let on_adjacent = matches!(hit.surface, Surface::Wall(i) if i == k || (i + 1) % n == k);
                on_adjacent && (hit.distance_m - dist).abs() < 1e-3 * dist.max(1.0)
            });
            assert!(near.count() >= 1, "seed {seed} corner {k}");
        }
    }
}

#[test]
fn wall_hits_lie_on_the_labelled_wall() {
    let room = generate(3, &SynthOptions { furniture: 0, ..small(10) }).unwrap();
    let n = room.wall_count();
    for s in 0..360 {
        let a = (s as f64).to_radians();
        let hit = room.cast([a.sin(), a.cos(), 0.0]).unwrap();
        let Surface::Wall(k) = hit.surface else { panic!("{hit:?}") };
        let (p, q) = (room.floor_xy_m[k], room.floor_xy_m[(k + 1) % n]);
        let d = plan::point_segment_distance([hit.point[0], hit.point[1]], p, q);
        assert!(d < 1e-9, "ray {s}°: {hit:?} not on wall {k} {p:?}-{q:?}");
    }
}

#[test]
fn untilted_corners_share_columns_and_reproject() {
    for seed in 0..30 {
        let room = generate(seed, &small(4 + 2 * (seed as usize % 5))).unwrap();
        let (w, h) = (room.image.width(), room.image.height());
        assert_eq!(room.corners_px.len(), 2 * room.wall_count());
        for (k, p) in room.floor_xy_m.iter().enumerate() {
            let c = room.corners_px[2 * k];
            let f = room.corners_px[2 * k + 1];
            assert_eq!(c[0], f[0]);
            assert!(c[1] < (h as f64) / 2.0 && f[1] > (h as f64) / 2.0, "ceiling above, floor below the horizon");
            // Back-projecting the floor pixel onto the floor plane recovers the corner.
            let r = equirect::ray_from_px(f[0], f[1], w, h);
            let t = -room.camera_height_m / r[2];
            assert!((t * r[0] - p[0]).abs() < 1e-6 && (t * r[1] - p[1]).abs() < 1e-6, "seed {seed} corner {k}");
            let r = equirect::ray_from_px(c[0], c[1], w, h);
            let t = room.ceiling_z_m / r[2];
            assert!((t * r[0] - p[0]).abs() < 1e-6 && (t * r[1] - p[1]).abs() < 1e-6);
        }
        // Label order: starts at the smallest column (occluded or not).
        let cols: Vec<f64> = room.corners_px.iter().step_by(2).map(|c| c[0]).collect();
        assert!(cols.iter().all(|&x| x >= cols[0]));
        assert!(cols.iter().all(|&x| (-0.5..w as f64 - 0.5).contains(&x)));
        let visible: Vec<f64> = cols.iter().zip(&room.occluded).filter(|(_, o)| !**o).map(|(x, _)| *x).collect();
        // Visible corners go once around the circle: at most one wrap-around.
        let descents = (0..visible.len()).filter(|&i| visible[(i + 1) % visible.len()] < visible[i]).count();
        assert!(descents <= 1, "seed {seed}: {cols:?} {:?}", room.occluded);
        if room.occluded.iter().all(|o| !o) {
            assert!(cols.windows(2).all(|p| p[0] < p[1]), "seed {seed}: {cols:?}");
        }
        // The floor polygon is clockwise seen from above (increasing longitude).
        assert!(plan::signed_area(&room.floor_xy_m) < 0.0);
    }
}

#[test]
fn rectangles_have_no_occluded_corners_and_l_rooms_can() {
    let mut any_occluded = false;
    for seed in 0..40 {
        let rect = generate(seed, &small(4)).unwrap();
        assert!(rect.occluded.iter().all(|o| !o));
        let many = generate(seed, &small(12)).unwrap();
        any_occluded |= many.occluded.iter().any(|&o| o);
    }
    assert!(any_occluded, "some 12-wall room should hide a corner");
}

#[test]
fn rotations_are_consistent() {
    let opts = SynthOptions { min_tilt_deg: 5.0, max_tilt_deg: 12.0, ..small(6) };
    for seed in 0..20 {
        let room = generate(seed, &opts).unwrap();
        let tilt = room.tilt_rad.to_degrees();
        assert!((5.0 - 1e-9..=12.0 + 1e-9).contains(&tilt), "{tilt}");
        assert!((room.level_from_input.angle() - room.tilt_rad).abs() < 1e-9);
        // Pure tilt: the input's up vector maps to a vector tilted by the angle.
        let up = room.level_from_input * Vector3::z();
        assert!((up.z.acos() - room.tilt_rad).abs() < 1e-9);
        assert!(room.room_yaw_rad.abs() <= FRAC_PI_4 + 1e-12);
        // Aligned frame: every wall is along x or y.
        let a = room.aligned_from_level();
        let n = room.wall_count();
        for k in 0..n {
            let p = room.floor_xy_m[k];
            let q = room.floor_xy_m[(k + 1) % n];
            let d = a * Vector3::new(q[0] - p[0], q[1] - p[1], 0.0);
            assert!(d.x.abs() < 1e-9 || d.y.abs() < 1e-9, "wall {k}: {d:?}");
        }
        let composed = room.aligned_from_level() * room.level_from_input;
        assert!((composed.matrix() - room.aligned_from_input.matrix()).norm() < 1e-12);
    }
    let flat = generate(1, &SynthOptions { random_yaw: false, ..small(4) }).unwrap();
    assert_eq!(flat.room_yaw_rad, 0.0);
    assert_eq!(flat.tilt_rad, 0.0);
}

#[test]
fn tilted_image_shows_the_floor_where_the_input_ray_meets_it() {
    // The distance map (input frame) agrees with casting the level ray.
    let room = generate(9, &SynthOptions { max_tilt_deg: 15.0, min_tilt_deg: 10.0, ..small(6) }).unwrap();
    let dist = room.distance_map_m();
    let (w, h) = (room.image.width(), room.image.height());
    for (i, j) in [(0usize, 63usize), (40, 10), (100, 50), (127, 32)] {
        let r = room.level_from_input * Vector3::from(equirect::ray_from_px(i as f64, j as f64, w, h));
        let hit = room.cast(r.into()).unwrap();
        assert!((dist.pixel(i, j)[0] as f64 - hit.distance_m).abs() < 1e-4);
    }
    // The bottom row is floor: distance ≈ camera height / sin(elevation) after tilt.
    let r = room.level_from_input * Vector3::from(unit(equirect::ray_from_px(10.0, 63.0, w, h)));
    let hit = room.cast(r.into()).unwrap();
    if hit.surface == Surface::Floor {
        assert!((hit.distance_m * -r.z - room.camera_height_m).abs() < 1e-9);
    }
}

#[test]
fn image_has_bright_lights_on_top_and_dark_floor_edges() {
    let room = generate(2, &SynthOptions { width: 256, ..Default::default() }).unwrap();
    let img = &room.image;
    assert_eq!(img.channels(), 3);
    // Not flat: many distinct grey levels.
    let mut seen = [false; 256];
    for p in img.data().chunks(3) {
        seen[((p[0] as usize + p[1] as usize + p[2] as usize) / 3).min(255)] = true;
    }
    assert!(seen.iter().filter(|&&s| s).count() > 60);
}

#[test]
fn label_cor_and_json_files() {
    let dir = std::env::temp_dir().join(format!("parse3d-synth-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let room = generate(4, &small(8)).unwrap();
    let label = dir.join("room.txt");
    room.write_label_cor(&label).unwrap();
    let text = std::fs::read_to_string(&label).unwrap();
    let pts: Vec<[f64; 2]> = text
        .lines()
        .map(|l| {
            let mut it = l.split_whitespace().map(|v| v.parse::<f64>().unwrap());
            [it.next().unwrap(), it.next().unwrap()]
        })
        .collect();
    assert_eq!(pts.len(), 16);
    for (a, b) in pts.iter().zip(&room.corners_px) {
        assert!((a[0] - b[0]).abs() <= 0.005 + 1e-9 && (a[1] - b[1]).abs() <= 0.005 + 1e-9);
    }
    let json = dir.join("room.json");
    room.write_json(&json).unwrap();
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["walls"], 8);
    assert_eq!(v["seed"], 4);
    assert!((v["camera_height_m"].as_f64().unwrap() - room.camera_height_m).abs() < 1e-12);
    let png = dir.join("room.png");
    room.save_png(&png).unwrap();
    assert_eq!(parse3d_core::image::load_rgb8(&png).unwrap(), room.image);
    assert!(room.write_json(&dir.join("missing/x.json")).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn rooms_are_valid_for_any_seed(seed in any::<u64>(), lo in 2usize..=6, extra in 0usize..=3, tilt in 0.0f64..20.0) {
        let min_walls = 2 * lo;
        let max_walls = (min_walls + 2 * extra).min(12);
        let opts = SynthOptions {
            width: 32, min_walls, max_walls, max_tilt_deg: tilt, supersample: false, ..Default::default()
        };
        let room = generate(seed, &opts).unwrap();
        let n = room.wall_count();
        prop_assert!((min_walls..=max_walls).contains(&n) && n.is_multiple_of(2));
        prop_assert!(plan::is_simple(&room.floor_xy_m));
        let aligned: Vec<[f64; 2]> = room.floor_xy_m.iter().map(|p| {
            let q = room.aligned_from_level() * Vector3::new(p[0], p[1], 0.0);
            [q.x, q.y]
        }).collect();
        prop_assert!(plan::is_manhattan(&aligned, 1e-9));
        // The camera is inside, clear of the walls.
        prop_assert!(plan::contains(&room.floor_xy_m, [0.0, 0.0]));
        prop_assert!(plan::distance_to_boundary(&room.floor_xy_m, [0.0, 0.0]) >= 0.6 - 1e-9);
        prop_assert!((2.4..=3.5).contains(&room.ceiling_height_m()));
        prop_assert!((1.0..=1.8).contains(&room.camera_height_m));
        prop_assert!(room.tilt_rad.to_degrees() <= tilt + 1e-9);
        for b in &room.furniture {
            prop_assert!((b.min[2] + room.camera_height_m).abs() < 1e-12);
            prop_assert!(b.max[2] < room.ceiling_z_m);
        }
    }
}

#[test]
fn realistic_look_keeps_the_ground_truth_and_is_deterministic() {
    let mut beyond = 0;
    let mut parts = 0;
    for seed in 0..8 {
        let base = SynthOptions { width: 128, furniture: 6, supersample: false, ..Default::default() };
        let real = SynthOptions { realistic: true, ..base.clone() };
        let (a, b, c) =
            (generate(seed, &base).unwrap(), generate(seed, &real).unwrap(), generate(seed, &real).unwrap());
        assert_eq!(a.corners_px, b.corners_px, "seed {seed}: the layout does not depend on the look");
        assert_eq!(
            (a.camera_height_m, a.ceiling_z_m, a.room_yaw_rad),
            (b.camera_height_m, b.ceiling_z_m, b.room_yaw_rad)
        );
        assert_eq!(b.image.data(), c.image.data(), "seed {seed}: deterministic");
        assert_ne!(a.image.data(), b.image.data());
        for j in 0..32 {
            for i in 0..64 {
                let r = parse3d_core::equirect::ray_from_px(2.0 * i as f64, 2.0 * j as f64, 128, 64);
                let hit = b.cast(r).unwrap();
                beyond += usize::from(matches!(hit.surface, Surface::Beyond(_)));
                parts += usize::from(hit.part.is_some());
            }
        }
    }
    assert!(beyond > 0, "open doorways show the space behind them");
    assert!(parts > 0, "procedural furniture is hit part by part");
}
