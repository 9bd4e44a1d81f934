//! The discrete search over selections: greedy additions with the depth term
//! weighted up, add/remove hill climbing, then swaps of layout planes and of
//! selected against unselected objects, each followed by hill climbing again.
//!
//! A move's price is [`State::delta`], which reads only the pixels it
//! touches; prices are cached and only those of candidates whose pixel
//! bounding boxes meet the last applied move's are recomputed (the others
//! cannot have changed).

use rayon::prelude::*;

use super::energy::State;
use super::grid::ItemEntries;
use super::{ComposeParams, SearchStats};

/// Moves must lower the weighted sum by more than this to be taken.
const EPS: f64 = 1e-6;

/// Runs the three phases on `state`; `plane_dirs[k]` is the direction of
/// layout item `n_objects + k`.
pub(crate) fn search(state: &mut State<'_>, params: &ComposeParams, plane_dirs: &[usize]) -> SearchStats {
    let mut stats = SearchStats::default();
    let w = params.weights.as_array();
    let mut greedy = w;
    greedy[0] *= params.greedy_depth_factor;
    stats.greedy_moves = descend(state, &greedy, true, &mut stats.evaluations);
    stats.hill_moves = descend(state, &w, false, &mut stats.evaluations);
    for _ in 0..params.max_swap_rounds {
        let moves = swap_moves(state, plane_dirs);
        stats.evaluations += moves.len();
        let best =
            moves.par_iter().map(|m| (state.delta(m, &w), *m)).min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        match best {
            Some((d, m)) if d < -EPS => {
                state.apply(&m);
                stats.swap_moves += 1;
                stats.hill_moves += descend(state, &w, false, &mut stats.evaluations);
            }
            _ => break,
        }
    }
    stats
}

/// Best-first single toggles of object candidates (only additions when
/// `adds_only`) until none lowers the weighted sum; returns the moves taken.
fn descend(state: &mut State<'_>, weights: &[f64; 4], adds_only: bool, evaluations: &mut usize) -> usize {
    let n = state.grid.n_objects;
    let mut price = vec![f64::INFINITY; n];
    let mut dirty = vec![true; n];
    let mut moves = 0;
    // Every toggle could in principle undo another; the cap keeps a cycle of
    // equal-cost moves from running forever.
    let cap = 4 * n + 4;
    while moves < cap {
        let todo: Vec<usize> = (0..n).filter(|&i| dirty[i]).collect();
        *evaluations += todo.len();
        let fresh: Vec<(usize, f64)> = todo
            .par_iter()
            .map(|&i| {
                let allowed = !(adds_only && state.selected[i]);
                (i, if allowed { state.delta(&[i as u32], weights) } else { f64::INFINITY })
            })
            .collect();
        for (i, d) in fresh {
            price[i] = d;
            dirty[i] = false;
        }
        let Some((best, d)) = price.iter().copied().enumerate().min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
        else {
            break;
        };
        if d >= -EPS {
            break;
        }
        state.apply(&[best as u32]);
        moves += 1;
        // A price reads only its candidate's pixels, and the move changed only its own: the prices of the
        // candidates sharing no pixel with it stand as they were.
        let moved = &state.grid.items[best];
        for i in neighbours(state, best) {
            if !dirty[i] && shares_a_pixel(&state.grid.items[i], moved) {
                dirty[i] = true;
            }
        }
        dirty[best] = true;
    }
    moves
}

/// Whether two items' entry lists (by ascending pixel) have a pixel in common.
fn shares_a_pixel(a: &ItemEntries, b: &ItemEntries) -> bool {
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].0.cmp(&b[j].0) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => return true,
        }
    }
    false
}

/// The object candidates that may share a grid pixel with candidate `item`.
fn neighbours<'s>(state: &'s State<'_>, item: usize) -> impl Iterator<Item = usize> + 's {
    state.grid.neighbours[item].iter().map(|&b| b as usize)
}

/// Every swap: each selected layout plane against the other planes of its
/// direction, and each selected object against its unselected rivals (the
/// candidates of its region and of regions much like it).
fn swap_moves(state: &State<'_>, plane_dirs: &[usize]) -> Vec<[u32; 2]> {
    let n = state.grid.n_objects;
    let mut moves = Vec::new();
    for (a, &da) in plane_dirs.iter().enumerate() {
        if !state.selected[n + a] {
            continue;
        }
        for (b, &db) in plane_dirs.iter().enumerate() {
            if db == da && b != a {
                moves.push([(n + a) as u32, (n + b) as u32]);
            }
        }
    }
    for a in (0..n).filter(|&a| state.selected[a]) {
        for &b in &state.grid.rivals[a] {
            if !state.selected[b as usize] {
                moves.push([a as u32, b]);
            }
        }
    }
    moves
}
