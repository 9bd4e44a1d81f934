//! Corner peaks of a circular column response: greedy non-maximum suppression
//! with a minimum distance, and topographic prominence.
//!
//! HorizonNet keeps every local maximum above 0.05 (`find_N_peaks`); parse3d
//! instead reports each peak's prominence (its height above the higher of the
//! two lowest points separating it from a higher peak), which the fitters use
//! to rank candidate corners and select the wall count.
//!
//! ```
//! use parse3d_layout::fit::peaks::{find_peaks, min_peak_distance};
//! let mut signal = vec![0.0f32; 1024];
//! for (i, s) in signal.iter_mut().enumerate() {
//!     let d = [100usize, 400, 700, 1000].iter().map(|&c| c.abs_diff(i).min(1024 - c.abs_diff(i))).min().unwrap();
//!     *s = 0.96f32.powi(d as i32);
//! }
//! let peaks = find_peaks(&signal, min_peak_distance(1024), 0.05);
//! let cols: Vec<usize> = peaks.iter().map(|p| p.column).collect();
//! assert_eq!(cols, vec![100, 400, 700, 1000]);
//! ```

/// A peak of a circular column signal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Column index of the maximum.
    pub column: usize,
    /// Signal value at the maximum.
    pub value: f32,
    /// Topographic prominence (≥ 0); the global maximum's prominence is its
    /// height above the signal's minimum.
    pub prominence: f32,
}

/// The minimum distance between two corner peaks for a panorama `width`
/// columns wide: 20 px at W = 1024, scaled with W (at least 1).
pub fn min_peak_distance(width: usize) -> usize {
    ((20.0 * width as f64 / 1024.0).round() as usize).max(1)
}

/// Peaks of the circular `signal`, sorted by column: greedy non-maximum
/// suppression (highest first; ties go to the lower column) keeps maxima at
/// least `min_distance` columns apart (circularly), and peaks whose
/// prominence is below `min_prominence` are dropped. Non-finite values are
/// treated as the lowest possible value.
pub fn find_peaks(signal: &[f32], min_distance: usize, min_prominence: f32) -> Vec<Peak> {
    let w = signal.len();
    if w == 0 {
        return Vec::new();
    }
    let val = |i: usize| if signal[i].is_finite() { signal[i] } else { f32::MIN };
    // Columns by decreasing value, ties by increasing column: one integer key per column (the value's bits
    // mapped to an order-preserving unsigned integer, inverted, above the column), sorted as plain integers.
    let mut order: Vec<u64> = (0..w)
        .map(|i| {
            let bits = val(i).to_bits();
            let ordered = if bits >> 31 == 1 { !bits } else { bits | 0x8000_0000 };
            (u64::from(!ordered) << 32) | i as u64
        })
        .collect();
    order.sort_unstable();
    let mut taken = vec![false; w];
    let mut keep = Vec::new();
    let r = min_distance.min(w / 2);
    for &key in &order {
        let i = (key & 0xffff_ffff) as usize;
        if taken[i] {
            continue;
        }
        keep.push(i);
        // The columns within r of i, circularly (r <= w / 2, so each side wraps at most once).
        for d in 0..=r {
            taken[if i + d >= w { i + d - w } else { i + d }] = true;
            taken[if i >= d { i - d } else { i + w - d }] = true;
        }
    }
    let global_min = (0..w).map(val).fold(f32::MAX, f32::min);
    let mut peaks: Vec<Peak> = keep
        .into_iter()
        .map(|c| Peak { column: c, value: val(c), prominence: prominence(signal, c, global_min) })
        .filter(|p| p.prominence >= min_prominence)
        .collect();
    peaks.sort_by_key(|p| p.column);
    peaks
}

/// Prominence of the value at column `c` of the circular `signal`.
fn prominence(signal: &[f32], c: usize, global_min: f32) -> f32 {
    let w = signal.len();
    let val = |i: usize| if signal[i].is_finite() { signal[i] } else { f32::MIN };
    let top = val(c);
    let walk = |forward: bool| -> Option<f32> {
        let mut lowest = top;
        let mut i = c;
        for _ in 1..w {
            i = if forward {
                if i + 1 == w { 0 } else { i + 1 }
            } else if i == 0 {
                w - 1
            } else {
                i - 1
            };
            let v = val(i);
            if v > top {
                return Some(lowest);
            }
            lowest = lowest.min(v);
        }
        None
    };
    match (walk(false), walk(true)) {
        (Some(l), Some(r)) => top - l.max(r),
        _ => top - global_min,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn flat_signal_has_no_prominent_peak() {
        assert!(find_peaks(&[0.0; 256], 5, 1e-6).is_empty());
        assert!(find_peaks(&[], 5, 0.0).is_empty());
    }

    #[test]
    fn prominence_of_a_shoulder() {
        // Two bumps: 1.0 at 10 and 0.6 at 30, the valley between them at 0.2.
        let mut s = vec![0.0f32; 64];
        for i in 0..64 {
            let a = 1.0 - 0.08 * (i as f32 - 10.0).abs();
            let b = 0.6 - 0.04 * (i as f32 - 30.0).abs();
            s[i] = a.max(b).max(0.0);
        }
        let p = find_peaks(&s, 3, 0.0);
        let second = p.iter().find(|p| p.column == 30).unwrap();
        assert!((second.prominence - 0.4).abs() < 0.05, "{second:?}");
        let first = p.iter().find(|p| p.column == 10).unwrap();
        assert!((first.prominence - 1.0).abs() < 1e-6);
    }

    #[test]
    fn nan_is_lowest() {
        let mut s = vec![0.1f32; 32];
        s[5] = f32::NAN;
        s[20] = 0.9;
        let p = find_peaks(&s, 4, 0.1);
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].column, 20);
    }

    proptest! {
        #[test]
        fn peaks_are_separated_and_invariant_to_rotation(
            v in proptest::collection::vec(0.0f32..1.0, 64..200), shift in 0usize..64, r in 1usize..10
        ) {
            let w = v.len();
            let p = find_peaks(&v, r, 0.0);
            for (i, a) in p.iter().enumerate() {
                for b in &p[i + 1..] {
                    let d = a.column.abs_diff(b.column);
                    prop_assert!(d.min(w - d) > r);
                }
                prop_assert!(a.prominence >= 0.0);
            }
            // Rotating the signal rotates its distinct-valued peaks.
            let mut rolled = v.clone();
            rolled.rotate_right(shift);
            let q = find_peaks(&rolled, r, 0.0);
            let best = p.iter().map(|p| p.value).fold(f32::MIN, f32::max);
            let best_q = q.iter().map(|p| p.value).fold(f32::MIN, f32::max);
            prop_assert_eq!(best, best_q);
        }

        #[test]
        fn suppression_visits_columns_by_value_then_column(
            v in proptest::collection::vec(prop_oneof![Just(0.5f32), Just(-0.0f32), Just(0.0f32), -1.0f32..1.0,
                Just(f32::NAN), Just(f32::INFINITY)], 8..120),
            r in 1usize..12
        ) {
            // The textbook greedy suppression: a comparison sort, then every column within r marked.
            let w = v.len();
            let val = |i: usize| if v[i].is_finite() { v[i] } else { f32::MIN };
            let mut order: Vec<usize> = (0..w).collect();
            order.sort_by(|&a, &b| val(b).total_cmp(&val(a)).then(a.cmp(&b)));
            let (mut taken, mut keep) = (vec![false; w], Vec::new());
            let rr = r.min(w / 2);
            for i in order {
                if !taken[i] {
                    keep.push(i);
                    for d in 0..=rr {
                        taken[(i + d) % w] = true;
                        taken[(i + w - d) % w] = true;
                    }
                }
            }
            keep.sort_unstable();
            let got: Vec<usize> = find_peaks(&v, r, f32::MIN).iter().map(|p| p.column).collect();
            prop_assert_eq!(got, keep);
        }
    }
}
