//! Corner error: the mean L2 distance between corresponding corners, in
//! percent of the image diagonal (`eval_cuboid.py`), after rolling both lists
//! so that they start at the corner pair of smallest ceiling column (the
//! canonical start of HorizonNet's data loader).
//!
//! ```
//! use parse3d_layout::metrics::corner_error::corner_error;
//! let gt = [[10.0, 100.0], [10.0, 400.0], [300.0, 100.0], [300.0, 400.0]];
//! let pred = [[300.0, 103.0], [300.0, 404.0], [10.0, 103.0], [10.0, 404.0]];
//! let e = corner_error(&pred, &gt, 1024, 512).unwrap();
//! assert!((e - 3.5 / (1024f64.hypot(512.0))).abs() < 1e-12);
//! ```

/// The corner list rolled to start at the pair of smallest ceiling column.
fn rolled(c: &[[f64; 2]]) -> impl Iterator<Item = &[f64; 2]> {
    let start =
        c.chunks_exact(2).enumerate().min_by(|a, b| a.1[0][0].total_cmp(&b.1[0][0])).map(|(k, _)| 2 * k).unwrap_or(0);
    c[start..].iter().chain(&c[..start])
}

/// The corner error of `pred` against `gt` as a fraction of the diagonal of a
/// `width x height` image (multiply by 100 for the field's percent). `None`
/// when the lists differ in length or are empty: corners then do not
/// correspond.
pub fn corner_error(pred: &[[f64; 2]], gt: &[[f64; 2]], width: usize, height: usize) -> Option<f64> {
    if pred.len() != gt.len() || gt.is_empty() || pred.len() % 2 == 1 {
        return None;
    }
    let sum: f64 = rolled(pred).zip(rolled(gt)).map(|(p, g)| (p[0] - g[0]).hypot(p[1] - g[1])).sum();
    Some(sum / gt.len() as f64 / (width as f64).hypot(height as f64))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn mismatched_counts_have_no_corner_error() {
        let gt = [[10.0, 100.0], [10.0, 400.0], [300.0, 100.0], [300.0, 400.0]];
        assert_eq!(corner_error(&gt[..2], &gt, 1024, 512), None);
        assert_eq!(corner_error(&gt, &gt, 1024, 512), Some(0.0));
    }

    proptest! {
        #[test]
        fn invariant_to_the_starting_pair(xs in proptest::collection::vec(0.0f64..1000.0, 4..10), k in 0usize..10, d in 0.0f64..5.0) {
            let gt: Vec<[f64; 2]> = xs.iter().flat_map(|&x| [[x, 100.0], [x, 400.0]]).collect();
            let pred: Vec<[f64; 2]> = gt.iter().map(|p| [p[0], p[1] + d]).collect();
            let n = gt.len() / 2;
            let shift = 2 * (k % n);
            let mut rot = pred.clone();
            rot.rotate_left(shift);
            let e = corner_error(&rot, &gt, 1024, 512).unwrap();
            prop_assert!((e - d / 1024f64.hypot(512.0)).abs() < 1e-9);
        }
    }
}
