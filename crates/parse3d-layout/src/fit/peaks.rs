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
    find_peaks_with_close(signal, min_distance, min_prominence, min_distance, min_prominence)
}

/// The peaks of [`find_peaks`] at `min_distance`, plus the peaks more than
/// `close_distance` columns (circularly) from every other one whose
/// prominence reaches `close_min_prominence` (corners closer than
/// `min_distance`), sorted by column. Of two such close peaks too near each
/// other the higher one stays. With `close_distance >= min_distance` this is
/// [`find_peaks`].
pub fn find_peaks_with_close(
    signal: &[f32],
    min_distance: usize,
    min_prominence: f32,
    close_distance: usize,
    close_min_prominence: f32,
) -> Vec<Peak> {
    let order = by_value(signal);
    let w = signal.len();
    let global_min = global_min(signal);
    let mut peaks: Vec<Peak> = suppress(&order, min_distance)
        .into_iter()
        .map(|c| Peak { column: c, value: val(signal, c), prominence: prominence(signal, c, global_min) })
        .filter(|p| p.prominence >= min_prominence)
        .collect();
    if close_distance < min_distance {
        let far = |a: usize, b: usize| {
            let d = a.abs_diff(b);
            d.min(w - d) > close_distance
        };
        let threshold = close_min_prominence.max(min_prominence);
        // Highest first, as the suppression keeps them.
        for c in suppress(&order, close_distance) {
            if peaks.iter().all(|p| far(p.column, c)) && prominence_reaches(signal, c, threshold, global_min) {
                peaks.push(Peak { column: c, value: val(signal, c), prominence: prominence(signal, c, global_min) });
            }
        }
    }
    peaks.sort_by_key(|p| p.column);
    peaks
}

/// The value of column `i`, non-finite values as the lowest possible one.
#[inline]
fn val(signal: &[f32], i: usize) -> f32 {
    if signal[i].is_finite() { signal[i] } else { f32::MIN }
}

fn global_min(signal: &[f32]) -> f32 {
    (0..signal.len()).map(|i| val(signal, i)).fold(f32::MAX, f32::min)
}

/// The columns of `signal` by descending value, ties by ascending column: one integer key per column (the
/// value's bits mapped to an order-preserving unsigned integer, inverted, above the column), sorted as plain
/// integers.
fn by_value(signal: &[f32]) -> Vec<usize> {
    let mut keys: Vec<u64> = (0..signal.len())
        .map(|i| {
            let bits = val(signal, i).to_bits();
            let ordered = if bits >> 31 == 1 { !bits } else { bits | 0x8000_0000 };
            (u64::from(!ordered) << 32) | i as u64
        })
        .collect();
    keys.sort_unstable();
    keys.into_iter().map(|key| (key & 0xffff_ffff) as usize).collect()
}

/// Greedy non-maximum suppression of the circular columns `order` (all of
/// them, highest first): each column not within `min_distance` of a kept one
/// is kept, in that order.
fn suppress(order: &[usize], min_distance: usize) -> Vec<usize> {
    let w = order.len();
    let mut taken = vec![false; w];
    let mut keep = Vec::new();
    let r = min_distance.min(w / 2);
    for &i in order {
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
    keep
}

/// Whether the prominence of column `c` reaches `threshold`, walking each
/// side only until the signal has dipped `threshold` below the peak or risen
/// above it: the same answer as comparing [`prominence`] (with the signal's
/// minimum `global_min`), in a step or two for the many slope and valley
/// columns a short suppression distance keeps.
fn prominence_reaches(signal: &[f32], c: usize, threshold: f32, global_min: f32) -> bool {
    if threshold <= 0.0 {
        return true;
    }
    let w = signal.len();
    let top = val(signal, c);
    // No prominence exceeds the height above the minimum, and a higher neighbour ends a walk at once.
    if top - global_min < threshold || val(signal, (c + 1) % w) > top || val(signal, (c + w - 1) % w) > top {
        return false;
    }
    let dips = |forward: bool| {
        let mut i = c;
        for _ in 1..w {
            i = if forward { (i + 1) % w } else { (i + w - 1) % w };
            let v = val(signal, i);
            if v > top {
                return false;
            }
            if top - v >= threshold {
                return true;
            }
        }
        false
    };
    dips(false) && dips(true)
}

/// Prominence of the value at column `c` of the circular `signal`.
fn prominence(signal: &[f32], c: usize, global_min: f32) -> f32 {
    let w = signal.len();
    let top = val(signal, c);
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
            let v = val(signal, i);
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

    /// HorizonNet's `0.96^d` corner target of corners `(column, height)`, circular.
    fn target(corners: &[(usize, f32)], w: usize) -> Vec<f32> {
        (0..w)
            .map(|i| {
                let d = |c: usize| c.abs_diff(i).min(w - c.abs_diff(i)) as i32;
                corners.iter().map(|&(c, h)| h * 0.96f32.powi(d(c))).fold(0.0, f32::max)
            })
            .collect()
    }

    #[test]
    fn close_corners_need_prominence() {
        // Corners 12 columns apart (the second a little lower, so that it has a higher neighbour) and one far away.
        let s = target(&[(100, 1.0), (112, 0.95), (400, 1.0)], 512);
        let cols = |p: Vec<Peak>| p.iter().map(|p| p.column).collect::<Vec<_>>();
        assert_eq!(cols(find_peaks(&s, 20, 0.03)), vec![100, 400]);
        let close = find_peaks_with_close(&s, 20, 0.03, 3, 0.15);
        assert_eq!(cols(close.clone()), vec![100, 112, 400]);
        assert!(close[1].prominence > 0.15 && close[1].prominence < 0.25, "{close:?}");
        assert_eq!(cols(find_peaks_with_close(&s, 20, 0.03, 3, 0.25)), vec![100, 400]);
        // A close distance at or above the minimum distance changes nothing.
        assert_eq!(find_peaks_with_close(&s, 20, 0.03, 20, 0.0), find_peaks(&s, 20, 0.03));
        // Candidates stay more than the close distance apart.
        let s = target(&[(100, 1.0), (103, 0.99)], 256);
        assert_eq!(cols(find_peaks_with_close(&s, 20, 0.01, 3, 0.01)), vec![100]);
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

        #[test]
        fn early_exit_prominence_test_agrees(
            v in proptest::collection::vec(0.0f32..1.0, 16..100), c in 0usize..16, threshold in 0.0f32..0.5,
            zero in proptest::bool::ANY
        ) {
            let threshold = if zero { 0.0 } else { threshold };
            let g = global_min(&v);
            prop_assert_eq!(prominence_reaches(&v, c, threshold, g), prominence(&v, c, g) >= threshold);
        }
    }
}
