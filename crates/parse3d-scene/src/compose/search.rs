//! The discrete search over selections: greedy additions with the depth term
//! weighted up, add/remove hill climbing, then swaps of layout planes and of
//! selected against unselected objects, each followed by hill climbing again.
//!
//! A move's price is [`State::delta`], which reads only the pixels it
//! touches. The price of toggling each object candidate is cached for the
//! whole search, term by term (so one cache serves the greedy weights and the
//! plain ones): after a move of an object, each candidate that shares pixels
//! with it has its price corrected on those pixels alone (what they add after
//! the move less what they added before), and the others' prices cannot have
//! changed. A move of a layout plane touches nearly every pixel, so it sends
//! every price to be computed afresh.

use rayon::prelude::*;

use super::energy::{State, TermSums};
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
    let mut prices = Prices::new(state.grid.n_objects);
    stats.greedy_moves = descend(state, &mut prices, &greedy, true, &mut stats.evaluations);
    stats.hill_moves = descend(state, &mut prices, &w, false, &mut stats.evaluations);
    for _ in 0..params.max_swap_rounds {
        let moves = swap_moves(state, plane_dirs);
        stats.evaluations += moves.len();
        let best =
            moves.par_iter().map(|m| (state.delta(m, &w), *m)).min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        match best {
            Some((d, m)) if d < -EPS => {
                for item in m {
                    prices.apply(state, item as usize);
                }
                stats.swap_moves += 1;
                stats.hill_moves += descend(state, &mut prices, &w, false, &mut stats.evaluations);
            }
            _ => break,
        }
    }
    stats
}

/// The cached price of toggling each object candidate, term by term (unweighted sums over its pixels).
pub(super) struct Prices {
    terms: Vec<TermSums>,
    /// Prices to compute afresh before they are next read.
    dirty: Vec<bool>,
}

impl Prices {
    /// `n` prices, all still to compute.
    pub fn new(n: usize) -> Self {
        Self { terms: vec![[0.0; 4]; n], dirty: vec![true; n] }
    }

    /// Computes the dirty prices afresh (in parallel); returns how many.
    pub fn refresh(&mut self, state: &State<'_>) -> usize {
        let todo: Vec<usize> = (0..self.terms.len()).filter(|&i| self.dirty[i]).collect();
        let fresh: Vec<TermSums> = todo.par_iter().map(|&i| state.delta_terms(&[i as u32])).collect();
        for (&i, t) in todo.iter().zip(fresh) {
            self.terms[i] = t;
            self.dirty[i] = false;
        }
        todo.len()
    }

    /// The weighted price of toggling candidate `i` (after [`Prices::refresh`]).
    pub fn price(&self, i: usize, weights: &[f64; 4]) -> f64 {
        (0..4).map(|t| weights[t] * self.terms[i][t]).sum()
    }

    /// Toggles `item` (an object candidate or a layout plane) in `state` and keeps the prices true. A price
    /// reads only its candidate's pixels, and the move changes only its own: a neighbour's price changes by
    /// what its share of the moved pixels costs after the move less what it cost before. The moved item's
    /// own price is recomputed at the next refresh, and a plane's move sends every price there.
    pub fn apply(&mut self, state: &mut State<'_>, item: usize) {
        if item >= self.terms.len() {
            state.apply(&[item as u32]);
            self.dirty.fill(true);
            return;
        }
        // A correction evaluates the shared pixels twice (before and after the move), a fresh price every
        // pixel of the candidate once: each neighbour gets the cheaper.
        let grid = state.grid;
        let (shared, fresh): (Vec<usize>, Vec<usize>) = grid.neighbours[item]
            .par_iter()
            .map(|&b| b as usize)
            .filter(|&i| i != item && !self.dirty[i])
            .partition(|&i| 2 * grid.shared_pixels(i, item) < grid.items[i].len());
        for i in fresh {
            self.dirty[i] = true;
        }
        let part = |state: &State<'_>, i: usize| state.delta_on_shared(i as u32, item as u32);
        let before: Vec<TermSums> = shared.par_iter().map(|&i| part(state, i)).collect();
        state.apply(&[item as u32]);
        let after: Vec<TermSums> = shared.par_iter().map(|&i| part(state, i)).collect();
        for ((&i, b), a) in shared.iter().zip(before).zip(after) {
            for t in 0..4 {
                self.terms[i][t] += a[t] - b[t];
            }
        }
        self.dirty[item] = true;
    }
}

/// Best-first single toggles of object candidates (only additions when
/// `adds_only`) until none lowers the weighted sum; returns the moves taken.
fn descend(
    state: &mut State<'_>,
    prices: &mut Prices,
    weights: &[f64; 4],
    adds_only: bool,
    evaluations: &mut usize,
) -> usize {
    let n = state.grid.n_objects;
    let mut moves = 0;
    // Every toggle could in principle undo another; the cap keeps a cycle of
    // equal-cost moves from running forever.
    let cap = 4 * n + 4;
    while moves < cap {
        *evaluations += prices.refresh(state);
        let best = (0..n)
            .filter(|&i| !(adds_only && state.selected[i]))
            .map(|i| (i, prices.price(i, weights)))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        match best {
            Some((i, d)) if d < -EPS => {
                prices.apply(state, i);
                moves += 1;
            }
            _ => break,
        }
    }
    moves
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
