use nalgebra::{Matrix4, Point3, Rotation3, Vector3};
use parry3d::query::{Ray, RayCast};
use parse3d_core::{Pinhole, TriMesh};
use proptest::prelude::*;

use super::*;

/// A closed box `[lo, hi]` with outward-facing triangles.
fn cuboid(lo: [f32; 3], hi: [f32; 3]) -> TriMesh {
    TriMesh::cuboid(lo, hi)
}

/// A UV sphere of `n` segments.
fn sphere(centre: [f32; 3], r: f32, n: usize) -> TriMesh {
    let mut positions = Vec::new();
    for j in 0..=n {
        let th = std::f32::consts::PI * j as f32 / n as f32;
        for i in 0..2 * n {
            let ph = std::f32::consts::PI * i as f32 / n as f32;
            positions.push([
                centre[0] + r * th.sin() * ph.cos(),
                centre[1] + r * th.sin() * ph.sin(),
                centre[2] + r * th.cos(),
            ]);
        }
    }
    let mut triangles = Vec::new();
    let m = 2 * n as u32;
    for j in 0..n as u32 {
        for i in 0..m {
            let (a, b) = (j * m + i, j * m + (i + 1) % m);
            let (c, d) = (a + m, b + m);
            triangles.push([a, c, b]);
            triangles.push([b, c, d]);
        }
    }
    let mut mesh = TriMesh::new(positions, triangles).unwrap();
    mesh.remove_degenerate_triangles();
    mesh
}

fn camera_640() -> Pinhole {
    Pinhole::new(525.0, 530.0, 319.5, 239.5, 640, 480).unwrap()
}

fn parry_mesh(m: &TriMesh) -> parry3d::shape::TriMesh {
    let pts = m.positions.iter().map(|p| parry3d::math::Point::new(p[0], p[1], p[2])).collect();
    parry3d::shape::TriMesh::new(pts, m.triangles.clone()).unwrap()
}

fn scene() -> TriMesh {
    let mut m = cuboid([-3.0, -2.0, 4.0], [3.0, 2.0, 4.2]);
    m.append(&sphere([0.3, -0.2, 2.5], 0.8, 40));
    m.append(&cuboid([-1.5, 0.5, 1.5], [-0.7, 1.2, 2.0]));
    m
}

#[test]
fn pinhole_depth_matches_parry_ray_casting() {
    let mesh = scene();
    let pose = Matrix4::new_translation(&Vector3::new(0.1, -0.05, 0.2))
        * Rotation3::from_euler_angles(0.05, -0.08, 0.03).to_homogeneous();
    let view = PinholeView::new(camera_640()).with_pose(pose);
    let out = render(&[&mesh], &Camera::Pinhole(view), RenderOptions::default()).unwrap();
    let parry = parry_mesh(&mesh);
    let cam = view.camera;
    let (mut both, mut only_one) = (0usize, 0usize);
    let mut worst = 0.0f64;
    for j in 0..cam.height {
        for i in 0..cam.width {
            let d = cam.ray_through_pixel(i, j);
            let o = pose.transform_point(&Point3::origin());
            let dir = pose.transform_vector(&Vector3::new(d[0], d[1], d[2]));
            let ray = Ray::new(
                parry3d::math::Point::new(o.x as f32, o.y as f32, o.z as f32),
                parry3d::math::Vector::new(dir.x as f32, dir.y as f32, dir.z as f32),
            );
            let reference = parry.cast_local_ray(&ray, 1e3, true);
            let ours = out.depth_m.data()[j * cam.width + i];
            match (reference, ours > 0.0) {
                (Some(t), true) => {
                    both += 1;
                    worst = worst.max((t as f64 - ours as f64).abs());
                }
                (None, false) => {}
                _ => only_one += 1,
            }
        }
    }
    assert!(worst < 1e-4, "worst depth difference {worst} m");
    assert!(both > 200_000, "{both} pixels hit");
    assert!(only_one < 20, "{only_one} pixels hit by one renderer only");
}

#[test]
fn closed_room_seen_from_inside_has_no_holes() {
    // Every pixel of a camera inside a closed room must hit a wall, including
    // the panorama seam and poles.
    let room = cuboid([-2.5, -1.7, -1.6], [3.1, 2.2, 1.2]);
    let pose = Matrix4::new_translation(&Vector3::new(0.2, 0.1, 0.05))
        * Rotation3::from_euler_angles(0.3, -0.2, 1.1).to_homogeneous();
    let pano = Camera::Equirect(EquirectView::new(512, 256).with_pose(pose));
    let out = render(&[&room], &pano, RenderOptions::default()).unwrap();
    assert!(out.depth_m.data().iter().all(|&d| d > 0.0), "holes in the panorama");
    let pin = Camera::Pinhole(PinholeView::new(camera_640()).with_pose(pose));
    let out = render(&[&room], &pin, RenderOptions::default()).unwrap();
    assert!(out.depth_m.data().iter().all(|&d| d > 0.0), "holes in the pinhole image");
}

#[test]
fn equirect_depth_is_ray_length_and_matches_parry() {
    let mesh = scene();
    let (w, h) = (256, 128);
    let out = render(&[&mesh], &Camera::Equirect(EquirectView::new(w, h)), RenderOptions::default()).unwrap();
    let parry = parry_mesh(&mesh);
    let mut both = 0;
    for j in 0..h {
        for i in 0..w {
            let r = parse3d_core::equirect::ray_from_px(i as f64, j as f64, w, h);
            let ray = Ray::new(
                parry3d::math::Point::origin(),
                parry3d::math::Vector::new(r[0] as f32, r[1] as f32, r[2] as f32),
            );
            let ours = out.depth_m.data()[j * w + i];
            if let (Some(t), true) = (parry.cast_local_ray(&ray, 1e3, true), ours > 0.0) {
                both += 1;
                assert!((t - ours).abs() < 1e-4, "pixel ({i}, {j}): {t} vs {ours}");
            }
        }
    }
    assert!(both > 1000);
}

#[test]
fn instances_far_depth_normals_and_triangles() {
    // A small square 1 m away in front of a large wall 3 m away.
    let near = TriMesh::new(
        vec![[-0.2, -0.2, 1.0], [0.2, -0.2, 1.0], [0.2, 0.2, 1.0], [-0.2, 0.2, 1.0]],
        vec![[0, 2, 1], [0, 3, 2]],
    )
    .unwrap();
    let wall = TriMesh::new(
        vec![[-9.0, -9.0, 3.0], [9.0, -9.0, 3.0], [9.0, 9.0, 3.0], [-9.0, 9.0, 3.0]],
        vec![[0, 1, 2], [0, 2, 3]],
    )
    .unwrap();
    let cam = Pinhole::new(100.0, 100.0, 31.5, 31.5, 64, 64).unwrap();
    let opts = RenderOptions { triangle_ids: true, normals: true };
    let out = render(&[&wall, &near], &Camera::Pinhole(PinholeView::new(cam)), opts).unwrap();
    let centre = 32 * 64 + 32;
    let corner = 0;
    assert_eq!(out.instance.data()[centre], 1);
    assert_eq!(out.instance.data()[corner], 0);
    assert!((out.depth_m.data()[centre] - 1.0).abs() < 1e-6);
    assert!((out.far_depth_m.data()[centre] - 3.0).abs() < 1e-6);
    assert!((out.far_depth_m.data()[corner] - 3.0).abs() < 1e-6);
    let n = out.normal.as_ref().unwrap().pixel(32, 32).to_vec();
    // The square winds so its normal faces the camera (−z).
    assert_eq!(n, vec![0.0, 0.0, -1.0]);
    assert_eq!(out.normal.as_ref().unwrap().pixel(0, 0), &[0.0, 0.0, 1.0]);
    assert!(out.triangle.as_ref().unwrap().data().iter().all(|&t| t < 2));
    let near_only = render(&[&near], &Camera::Pinhole(PinholeView::new(cam)), opts).unwrap();
    assert_eq!(near_only.instance.data()[corner], NO_HIT);
    assert_eq!(near_only.triangle.unwrap().data()[corner], NO_HIT);
    assert_eq!(near_only.depth_m.data()[corner], 0.0);
}

#[test]
fn near_and_far_planes_clip_exactly() {
    // A floor from behind the camera to far ahead (y = 1 below the camera).
    let floor = TriMesh::new(
        vec![[-5.0, 1.0, -5.0], [5.0, 1.0, -5.0], [5.0, 1.0, 50.0], [-5.0, 1.0, 50.0]],
        vec![[0, 2, 1], [0, 3, 2]],
    )
    .unwrap();
    let mut view = PinholeView::new(camera_640());
    view.near_m = 2.0;
    view.far_m = 10.0;
    let d = render_depth(&floor, &view).unwrap();
    let hits: Vec<f32> = d.data().iter().copied().filter(|&z| z > 0.0).collect();
    assert!(!hits.is_empty());
    assert!(hits.iter().all(|&z| (2.0..=10.0).contains(&z)), "depth outside near/far");
    // Row j sees the floor at z = fy / (j − cy); rows with z in range are hit.
    for j in 240..480 {
        let z = 530.0 / (j as f64 - 239.5);
        let got = d.pixel(320, j)[0] as f64;
        if (2.01..9.99).contains(&z) {
            assert!((got - z).abs() < 1e-4, "row {j}: {got} vs {z}");
        } else if !(1.99..10.01).contains(&z) {
            assert_eq!(got, 0.0, "row {j}");
        }
    }
}

#[test]
fn bad_input_is_rejected() {
    let mut m = cuboid([0.0; 3], [1.0; 3]);
    let view = PinholeView::new(camera_640());
    m.positions[0][0] = f32::NAN;
    assert!(matches!(render_depth(&m, &view), Err(SceneError::Core(_))));
    let m = cuboid([0.0; 3], [1.0; 3]);
    let mut bad = view;
    bad.near_m = -1.0;
    assert!(matches!(render_depth(&m, &bad), Err(SceneError::Camera { .. })));
    let bad = view.with_pose(Matrix4::new_scaling(2.0));
    assert!(matches!(render_depth(&m, &bad), Err(SceneError::Camera { .. })));
    let pano = Camera::Equirect(EquirectView::new(0, 10));
    assert!(render(&[&m], &pano, RenderOptions::default()).is_err());
    // Degenerate triangles and an empty mesh draw nothing.
    let flat =
        TriMesh::new(vec![[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [2.0, 0.0, 1.0]], vec![[0, 1, 2], [0, 0, 1]]).unwrap();
    assert!(render_depth(&flat, &view).unwrap().data().iter().all(|&z| z == 0.0));
    assert!(render_depth(&TriMesh::default(), &view).unwrap().data().iter().all(|&z| z == 0.0));
}

#[test]
fn real_bunny_matches_parry() {
    let Some(p) = parse3d_core::testdata::shared_data("meshes/stanford_bunny_trimesh.ply") else { return };
    let mesh = parse3d_core::mesh::load_mesh(&p).unwrap();
    let (lo, hi) = mesh.bounds().unwrap();
    let c: Vec<f64> = (0..3).map(|k| 0.5 * (lo[k] + hi[k]) as f64).collect();
    // Look at the bunny from 0.4 m along +z of the world (camera looking −z: flip y and z).
    let pose = Matrix4::new(1.0, 0.0, 0.0, c[0], 0.0, -1.0, 0.0, c[1], 0.0, 0.0, -1.0, c[2] + 0.4, 0.0, 0.0, 0.0, 1.0);
    let cam = Pinhole::new(400.0, 400.0, 159.5, 119.5, 320, 240).unwrap();
    let view = PinholeView::new(cam).with_pose(pose);
    let d = render_depth(&mesh, &view).unwrap();
    let parry = parry_mesh(&mesh);
    let mut both = 0;
    for j in 0..240 {
        for i in 0..320 {
            let r = cam.ray_through_pixel(i, j);
            let dir = pose.transform_vector(&Vector3::new(r[0], r[1], r[2]));
            let ray = Ray::new(
                parry3d::math::Point::new(c[0] as f32, c[1] as f32, (c[2] + 0.4) as f32),
                parry3d::math::Vector::new(dir.x as f32, dir.y as f32, dir.z as f32),
            );
            let ours = d.data()[j * 320 + i];
            if let (Some(t), true) = (parry.cast_local_ray(&ray, 10.0, true), ours > 0.0) {
                both += 1;
                assert!((t - ours).abs() < 1e-4, "pixel ({i}, {j}): {t} vs {ours}");
            }
        }
    }
    assert!(both > 5000, "{both}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn moving_scene_and_camera_together_changes_nothing(tx in -5.0f64..5.0, ty in -5.0f64..5.0,
                                                       yaw in -3.0f64..3.0, pitch in -1.0f64..1.0) {
        let mesh = sphere([0.0, 0.0, 3.0], 1.0, 16);
        let cam = Pinhole::new(60.0, 60.0, 31.5, 23.5, 64, 48).unwrap();
        let base = render_depth(&mesh, &PinholeView::new(cam)).unwrap();
        let world_from_scene = Matrix4::new_translation(&Vector3::new(tx, ty, 0.5 * tx))
            * Rotation3::from_euler_angles(pitch, yaw, 0.2).to_homogeneous();
        let moved = parse3d_core::mesh::transform::transformed(&mesh, &world_from_scene).unwrap();
        let d = render_depth(&moved, &PinholeView::new(cam).with_pose(world_from_scene)).unwrap();
        let mut differ = 0;
        for (a, b) in base.data().iter().zip(d.data()) {
            if (*a > 0.0) != (*b > 0.0) { differ += 1; }
            else { prop_assert!((a - b).abs() < 1e-4); }
        }
        prop_assert!(differ <= 3, "{} pixels changed coverage", differ);
    }

    #[test]
    fn panorama_yaw_shifts_columns(shift in 0usize..64) {
        // Turning the camera about z by a whole number of columns shifts the image.
        let mesh = scene();
        let (w, h) = (64, 32);
        let base = render(&[&mesh], &Camera::Equirect(EquirectView::new(w, h)), RenderOptions::default()).unwrap();
        let yaw = shift as f64 * std::f64::consts::TAU / w as f64;
        // A camera turned by −yaw about z sees at column i what the base sees at i − shift.
        let pose = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw).to_homogeneous();
        let turned = render(&[&mesh], &Camera::Equirect(EquirectView::new(w, h).with_pose(pose)), RenderOptions::default()).unwrap();
        let mut mismatch = 0;
        for j in 0..h {
            for i in 0..w {
                let a = base.depth_m.data()[j * w + (i + w - shift) % w];
                let b = turned.depth_m.data()[j * w + i];
                if (a - b).abs() > 1e-3 { mismatch += 1; }
            }
        }
        prop_assert!(mismatch <= 4, "{} pixels differ", mismatch);
    }
}

#[test]
fn scratch_depth_equals_render_of_the_transformed_mesh() {
    let mesh = sphere([0.1, -0.2, 0.0], 0.5, 12);
    let view = PinholeView::new(Pinhole::new(60.0, 62.0, 31.0, 22.0, 64, 48).unwrap());
    let mut scratch = DepthScratch::default();
    // A turn, a uniform scale and a translation in front of the camera.
    for (k, s) in [1.0f64, 0.7, 1.3].into_iter().enumerate() {
        let r = Rotation3::from_euler_angles(0.3 * k as f64, 0.2, -0.5).to_homogeneous();
        let m = Matrix4::new_translation(&Vector3::new(0.2, 0.1, 3.0 + k as f64)) * r * Matrix4::new_scaling(s);
        let moved = parse3d_core::mesh::transform::transformed(&mesh, &m).unwrap();
        let expected = render_depth(&moved, &view).unwrap();
        let got = scratch.render_depth(&mesh, &view, &m).unwrap();
        assert_eq!(got.len(), 64 * 48);
        let hits = got.iter().filter(|&&d| d > 0.0).count();
        let expected_hits = expected.data().iter().filter(|&&d| d > 0.0).count();
        assert!(hits > 50, "{hits} pixels hit, render gives {expected_hits}");
        // The transformed mesh is rounded to f32 before rendering: a pixel on
        // the silhouette may flip, depths agree to rounding.
        let mut flipped = 0;
        for (a, b) in got.iter().zip(expected.data()) {
            if (*a == 0.0) != (*b == 0.0) {
                flipped += 1;
            } else {
                assert!((a - b).abs() < 1e-4, "{a} vs {b}");
            }
        }
        assert!(flipped <= 2, "{flipped} pixels differ in coverage");
    }
    let bad = Matrix4::zeros();
    assert!(scratch.render_depth(&mesh, &view, &bad).is_err());
}

#[test]
fn scratch_near_far_is_the_sphere_chord() {
    // A sphere of radius 0.5 centred 3 m ahead: through the centre pixel the
    // front is at 2.5 m and the back at 3.5 m; elsewhere far >= near.
    let mesh = sphere([0.0, 0.0, 0.0], 0.5, 24);
    let view = PinholeView::new(Pinhole::new(60.0, 60.0, 32.0, 24.0, 65, 49).unwrap());
    let m = Matrix4::new_translation(&Vector3::new(0.0, 0.0, 3.0));
    let mut scratch = DepthScratch::default();
    let near_only = scratch.render_depth(&mesh, &view, &m).unwrap().to_vec();
    let (near, far) = scratch.render_near_far(&mesh, &view, &m).unwrap();
    assert_eq!(near, &near_only[..]);
    let c = 24 * 65 + 32;
    assert!((near[c] - 2.5).abs() < 0.01 && (far[c] - 3.5).abs() < 0.01, "{} {}", near[c], far[c]);
    for (n, f) in near.iter().zip(far) {
        assert_eq!(*n == 0.0, *f == 0.0);
        assert!(f >= n);
    }
}

#[test]
fn sampled_view_sees_the_rays_of_its_pixels() {
    let view = PinholeView::new(Pinhole::new(500.0, 510.0, 319.5, 239.5, 640, 480).unwrap());
    let s = view.sampled([3, 5], 4, (100, 80)).unwrap();
    // Sample (i, j) is full-resolution pixel (3 + 4i, 5 + 4j): the same ray.
    for (i, j) in [(0usize, 0usize), (10, 7), (99, 79)] {
        let (x, y) = ((3 + 4 * i) as f64, (5 + 4 * j) as f64);
        let full = [(x - 319.5) / 500.0, (y - 239.5) / 510.0];
        let c = &s.camera;
        let sub = [(i as f64 - c.cx) / c.fx, (j as f64 - c.cy) / c.fy];
        assert!((full[0] - sub[0]).abs() < 1e-12 && (full[1] - sub[1]).abs() < 1e-12);
    }
    assert!(view.sampled([0, 0], 0, (10, 10)).is_err());
}

#[test]
fn front_faces_of_closed_meshes_give_the_same_depth() {
    // Two overlapping outward-wound boxes, turned, scaled and moved in front of the camera, mirrored or not.
    let mut mesh = cuboid([-0.4, -0.3, -0.2], [0.3, 0.2, 0.4]);
    mesh.append(&cuboid([0.0, -0.5, 0.1], [0.6, 0.1, 0.7]));
    let view = PinholeView::new(Pinhole::new(60.0, 62.0, 31.0, 22.0, 64, 48).unwrap());
    let mut scratch = DepthScratch::default();
    for (k, mirror) in [(0, 1.0), (1, 1.0), (2, -1.0)] {
        let r = Rotation3::from_euler_angles(0.4 * k as f64, -0.3, 0.7).to_homogeneous();
        let flip = Matrix4::new_nonuniform_scaling(&Vector3::new(mirror, 1.0, 1.0));
        let m =
            Matrix4::new_translation(&Vector3::new(0.1, -0.1, 2.5 + k as f64)) * r * flip * Matrix4::new_scaling(1.2);
        let both = scratch.render_depth(&mesh, &view, &m).unwrap().to_vec();
        let front = scratch.render_depth_faces(&mesh, &view, &m, Faces::Front).unwrap();
        assert!(both.iter().filter(|&&d| d > 0.0).count() > 100);
        assert_eq!(front, &both[..], "pose {k}");
    }
    // Seen through an inward-wound mesh, the front faces are the far ones: culling shows.
    let inward =
        TriMesh::new(mesh.positions.clone(), mesh.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect()).unwrap();
    let m = Matrix4::new_translation(&Vector3::new(0.0, 0.0, 3.0));
    let both = scratch.render_depth(&inward, &view, &m).unwrap().to_vec();
    let front = scratch.render_depth_faces(&inward, &view, &m, Faces::Front).unwrap();
    assert!(front.iter().zip(&both).any(|(f, b)| *f > *b + 0.1), "the back faces were drawn");
}
