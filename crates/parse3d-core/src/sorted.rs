//! Searches in sorted slices.
//!
//! ```
//! use parse3d_core::sorted::gallop;
//! let keys = [1, 3, 3, 8, 13, 21];
//! assert_eq!(gallop(&keys, |&k| k < 8), 3);
//! assert_eq!(gallop(&keys, |&k| k < 100), keys.len());
//! ```

/// The first position of `list` whose element is not `below`, for a `list` where every element that is
/// `below` comes first (a sorted list and `below = |x| x < key`). It doubles its step from the front and
/// finishes with a binary search, so it costs `O(log d)` for an answer at position `d`: the search to use
/// when walking forward through a long sorted list in short hops.
pub fn gallop<T>(list: &[T], below: impl Fn(&T) -> bool) -> usize {
    let mut hi = 1;
    while hi < list.len() && below(&list[hi - 1]) {
        hi *= 2;
    }
    let lo = hi / 2;
    let hi = hi.min(list.len());
    lo + list[lo..hi].partition_point(below)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn gallop_agrees_with_partition_point(mut v in prop::collection::vec(0u32..50, 0..40), key in 0u32..60) {
            v.sort_unstable();
            prop_assert_eq!(gallop(&v, |&x| x < key), v.partition_point(|&x| x < key));
        }
    }
}
