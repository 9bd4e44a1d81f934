use super::*;

fn block(n: [i32; 3]) -> Vec<[f32; 3]> {
    let mut out = Vec::new();
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                out.push([i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5]);
            }
        }
    }
    out
}

#[test]
fn alternation_grows_a_small_box_inside_the_block() {
    let q = block([8, 4, 2]);
    let neg: Vec<[f32; 3]> = (0..12 * 8 * 6)
        .map(|i| [(i / 48) as f32 - 1.5, (i / 6 % 8) as f32 - 1.5, (i % 6) as f32 - 1.5])
        .filter(|p| !q.contains(p))
        .collect();
    let field = Field::new(&q, &neg, 2.0).unwrap();
    let start = BoxParams::from_half_sizes([1.0, 1.0, 0.5], [3.0, 2.0, 1.0], [0.0; 3]);
    let coarse = alternate(&field, start, 1, Budget { max_iters: 30, tolerance: 0.0 });
    let fine = alternate(&field.with_sigma(0.5), coarse, 1, Budget { max_iters: 30, tolerance: 0.0 });
    assert!(field.with_sigma(0.5).energy(&fine) > field.with_sigma(0.5).energy(&start));
    let (h, h0) = (fine.half_sizes(), start.half_sizes());
    assert!((0..3).all(|k| h[k] > h0[k] && h[k] < 4.5), "{h:?}");
    let c = fine.centre();
    assert!((0.0..8.0).contains(&c[0]) && (0.0..4.0).contains(&c[1]) && (0.0..2.0).contains(&c[2]), "{c:?}");
}

#[test]
fn a_stage_never_loses_energy() {
    let q = block([3, 3, 3]);
    let field = Field::new(&q, &[], 1.0).unwrap();
    let start = BoxParams::from_half_sizes([1.5; 3], [1.5; 3], [0.0; 3]);
    let after = maximise(&field, start, ROTATION, Budget { max_iters: 10, tolerance: 1e-3 });
    assert!(field.energy(&after) >= field.energy(&start));
}
