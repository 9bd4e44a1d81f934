use parse3d_core::{Pinhole, TriMesh};
use proptest::prelude::*;

use super::*;
use crate::render::PinholeView;

/// The rasteriser without spans: every pixel of every row of the triangle's
/// bounds tested exactly as [`draw_triangles`] tests the pixels it is unsure of.
fn reference(setups: &[Setup], rays: &Rays, w: usize, h: usize, range: (f64, f64)) -> (Vec<f32>, Vec<f32>, Vec<u32>) {
    let (mut near, mut far, mut win) =
        (vec![f32::INFINITY; w * h], vec![f32::NEG_INFINITY; w * h], vec![NO_HIT; w * h]);
    for (si, s) in setups.iter().enumerate() {
        let n = plane_normal(&s.c);
        for j in s.rows.0 as usize..=s.rows.1 as usize {
            let (p, q, z) = (rays.p[j], rays.q[j], rays.s[j]);
            let k: [[f64; 3]; 3] = std::array::from_fn(|e| [s.c[e][0] * p, s.c[e][1] * q, s.c[e][2] * z]);
            let kn = [n[0] * p, n[1] * q, n[2] * z];
            for &(c0, c1) in &s.cols {
                for i in c0 as usize..=c1 as usize {
                    let (x, y) = (rays.xs[i], rays.ys[i]);
                    if k.iter().any(|k| k[0] * x + k[1] * y + k[2] < 0.0) {
                        continue;
                    }
                    let t = s.d / (kn[0] * x + kn[1] * y + kn[2]);
                    if !(t >= range.0 && t <= range.1 && t.is_finite()) {
                        continue;
                    }
                    let (tf, px) = (t as f32, j * w + i);
                    if tf < near[px] {
                        near[px] = tf;
                        win[px] = si as u32;
                    }
                    far[px] = far[px].max(tf);
                }
            }
        }
    }
    (near, far, win)
}

/// The spans and both CPU versions give exactly the
/// reference's buffers, for triangles of every size and slant (slivers and
/// near edge-on ones included), on a pinhole and an equirectangular camera.
fn check_against_reference(tris: &[[[f32; 3]; 3]]) {
    let positions: Vec<[f32; 3]> = tris.iter().flatten().copied().collect();
    let triangles: Vec<[u32; 3]> = (0..tris.len() as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    let Ok(mesh) = TriMesh::new(positions, triangles) else { return };
    let pinhole = Camera::Pinhole(PinholeView::new(Pinhole::new(80.0, 83.0, 47.3, 29.6, 97, 61).unwrap()));
    let equirect = Camera::Equirect(crate::render::EquirectView::new(128, 64));
    for camera in [pinhole, equirect] {
        let (w, h) = camera.size();
        let setups = setups(&[&mesh], &camera);
        let rays = Rays::new(&camera);
        let range = camera.range();
        let expected = reference(&setups, &rays, w, h, range);
        let list: Vec<u32> = (0..setups.len() as u32).collect();
        let (mut near, mut far, mut win) =
            (vec![f32::INFINITY; w * h], vec![f32::NEG_INFINITY; w * h], vec![NO_HIT; w * h]);
        let job = BandJob { setups: &setups, list: &list, rays: &rays, j0: 0, w, range };
        draw_band(&job, Band { near: &mut near, far: Some(&mut far), win: &mut win });
        let same = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same(&near, &expected.0) && same(&far, &expected.1) && win == expected.2);
        // The portable version (the one without AVX2) and the one without the far buffer agree too.
        let (mut near2, mut win2) = (vec![f32::INFINITY; w * h], vec![NO_HIT; w * h]);
        draw_band_portable(&job, Band { near: &mut near2, far: None, win: &mut win2 });
        assert!(same(&near2, &expected.0) && win2 == expected.2);
    }
}

#[test]
fn spans_draw_what_the_per_pixel_test_draws() {
    // A fan of slivers about one vertex, a triangle seen nearly edge-on, and one crossing the near plane.
    let mut tris = Vec::new();
    for k in 0..24 {
        let a = k as f32 * 0.26;
        tris.push([[0.0, 0.0, 3.0], [a.cos(), a.sin(), 3.0], [(a + 0.01).cos(), (a + 0.01).sin(), 3.0]]);
    }
    tris.push([[-1.0, 0.2, 2.0], [1.0, 0.2, 2.0], [0.0, 0.2001, 5.0]]);
    tris.push([[-1.0, -1.0, -1.0], [1.0, -0.5, 4.0], [0.5, 1.0, 2.0]]);
    check_against_reference(&tris);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn random_triangles_draw_as_the_per_pixel_test_draws(
        tris in prop::collection::vec(prop::array::uniform3(prop::array::uniform3(-3.0f32..3.0)), 1..40),
        depth in 0.5f32..6.0,
    ) {
        let moved: Vec<[[f32; 3]; 3]> =
            tris.iter().map(|t| t.map(|p| [p[0], p[1], p[2] + depth])).collect();
        check_against_reference(&moved);
    }
}
