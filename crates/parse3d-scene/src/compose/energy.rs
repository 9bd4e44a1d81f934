//! The per-pixel terms of Eq. 4.5 and the incremental state of a selection.
//!
//! Each grid pixel keeps the entries of the selected items that touch it
//! (a few: the layout planes it faces and the objects over it), the nearest
//! selected plane's depth, and its four terms. A move (one or two items
//! toggled) is priced by walking the pixels of its items and recomputing each
//! from the kept entries with the toggled ones added or taken out, so its
//! price grows with its items' pixels, not with the number of candidates.
//! The planes enter a pixel's terms only through the nearest of them, so a
//! move of objects reads that depth and walks the pixel's object entries
//! alone.

use super::grid::{Entry, Grid, IN_REGION, RENDERED};
use super::{ComposeParams, EnergyTerms};
use parse3d_core::sorted::gallop;
use rayon::prelude::*;

/// The four terms of one pixel: depth, object, region overlap, 3D overlap.
pub(crate) type Terms = [f32; 4];

/// Sums of the four terms over pixels (or of their changes).
pub(crate) type TermSums = [f64; 4];

/// Per-pixel constants of the terms.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TermParams {
    /// `log2(1 + allowance)`: relative depth errors below it cost nothing.
    allowance: f32,
    /// The clip of the log2 depth error (above the allowance).
    clip: f32,
    /// The clip of a pixel's 3D overlap, metres.
    overlap_clip: f32,
}

impl TermParams {
    pub fn new(params: &ComposeParams) -> Self {
        Self {
            allowance: (1.0 + params.depth_allowance).log2() as f32,
            clip: params.depth_clip_log2 as f32,
            overlap_clip: params.overlap_clip_m as f32,
        }
    }
}

/// The terms of one pixel whose selected object entries are `objects` and
/// whose nearest selected layout plane is at depth `layout` (infinite for
/// none; see the module docs of `compose`). Where an object and the plane
/// are equally near, the plane is the surface seen.
pub(crate) fn pixel_terms(objects: &[Entry], layout: f32, observed: f32, p_object: f32, k: &TermParams) -> Terms {
    let (mut front, mut regions) = (f32::INFINITY, 0u32);
    for e in objects {
        if e.flags & IN_REGION != 0 {
            regions += 1;
        }
        if e.flags & RENDERED != 0 {
            front = front.min(e.front);
        }
    }
    let front_is_object = front < layout;
    let front = front.min(layout);
    let (depth, object) = if observed > 0.0 {
        let d = if front.is_finite() {
            ((front / observed).log2().abs() - k.allowance).clamp(0.0, k.clip) / k.clip
        } else {
            1.0
        };
        (d, (f32::from(u8::from(front_is_object)) - p_object).abs())
    } else {
        (0.0, 0.0)
    };
    let drawn = |e: &Entry| e.flags & RENDERED != 0;
    let mut overlap = 0.0f32;
    for (a, ea) in objects.iter().enumerate() {
        if !drawn(ea) {
            continue;
        }
        overlap += (ea.back - ea.front.max(layout)).max(0.0);
        for eb in objects[a + 1..].iter().filter(|e| drawn(e)) {
            overlap += (ea.back.min(eb.back) - ea.front.max(eb.front)).max(0.0);
        }
    }
    [depth, object, regions.saturating_sub(1) as f32, overlap.min(k.overlap_clip) / k.overlap_clip]
}

/// The nearest of `planes`' fronts (infinite for none).
fn nearest_plane<'a>(planes: impl Iterator<Item = &'a Entry>) -> f32 {
    planes.fold(f32::INFINITY, |m, e| m.min(e.front))
}

/// A selection of items, each pixel's selected entries and its cached terms.
#[derive(Debug, Clone)]
pub(crate) struct State<'g> {
    pub grid: &'g Grid,
    pub selected: Vec<bool>,
    /// The selected objects' entries at each pixel.
    kept: Vec<Vec<Entry>>,
    /// The selected layout planes' entries at each pixel.
    kept_planes: Vec<Vec<Entry>>,
    /// The nearest selected plane's depth at each pixel (infinite for none).
    layout: Vec<f32>,
    terms: Vec<Terms>,
    sums: [f64; 4],
    k: TermParams,
}

impl<'g> State<'g> {
    /// The state of `selected` (one flag per item), computed pixel by pixel.
    pub fn new(grid: &'g Grid, selected: Vec<bool>, k: TermParams) -> Self {
        let (mut kept, mut kept_planes) = (vec![Vec::new(); grid.len()], vec![Vec::new(); grid.len()]);
        for (i, list) in grid.items.iter().enumerate() {
            if selected[i] {
                let to = if i < grid.n_objects { &mut kept } else { &mut kept_planes };
                for &(p, e) in list {
                    to[p as usize].push(e);
                }
            }
        }
        let layout: Vec<f32> = kept_planes.par_iter().map(|es| nearest_plane(es.iter())).collect();
        let terms: Vec<Terms> = kept
            .par_iter()
            .zip(&layout)
            .enumerate()
            .map(|(p, (es, &l))| pixel_terms(es, l, grid.observed[p], grid.p_object[p], &k))
            .collect();
        let sums = sum_terms(&terms);
        Self { grid, selected, kept, kept_planes, layout, terms, sums, k }
    }

    /// The terms as means over the grid pixels, and their weighted total.
    pub fn energy(&self, weights: &[f64; 4]) -> EnergyTerms {
        EnergyTerms::from_sums(&self.sums, self.grid.len(), weights)
    }

    /// Whether `item` is a layout plane.
    fn is_plane(&self, item: u32) -> bool {
        item as usize >= self.grid.n_objects
    }

    /// Whether the kept entry `e` stays once `flips` are toggled: it is not of a selected item taken out.
    fn stays(&self, flips: &[u32], e: &Entry) -> bool {
        !flips.iter().any(|&i| i == e.item && self.selected[i as usize])
    }

    /// The terms pixel `p` would have with `entries` of the toggled items
    /// (`None` where an item does not touch `p`) toggled. The pixel's object
    /// entries after the toggle are gathered into `buf`; its nearest plane is
    /// the cached one unless a plane is toggled.
    fn toggled_terms(&self, p: usize, flips: &[u32], entries: &[Option<&Entry>], buf: &mut Vec<Entry>) -> Terms {
        let added =
            || flips.iter().zip(entries).filter_map(|(&i, e)| (!self.selected[i as usize]).then_some(*e).flatten());
        let layout = if flips.iter().any(|&i| self.is_plane(i)) {
            let kept = self.kept_planes[p].iter().filter(|e| self.stays(flips, e));
            nearest_plane(kept.chain(added().filter(|e| self.is_plane(e.item))))
        } else {
            self.layout[p]
        };
        buf.clear();
        buf.extend(self.kept[p].iter().filter(|e| self.stays(flips, e)));
        buf.extend(added().filter(|e| !self.is_plane(e.item)));
        pixel_terms(buf, layout, self.grid.observed[p], self.grid.p_object[p], &self.k)
    }

    /// The change of the weighted sum (not yet divided by the pixel count)
    /// when `flips` (one or two distinct items) are toggled.
    pub fn delta(&self, flips: &[u32], weights: &[f64; 4]) -> f64 {
        let d = self.delta_terms(flips);
        (0..4).map(|t| weights[t] * d[t]).sum()
    }

    /// The change of each term's sum when `flips` (one or two distinct items) are toggled.
    pub fn delta_terms(&self, flips: &[u32]) -> TermSums {
        let mut d = [0.0; 4];
        let mut buf = Vec::new();
        for_union(self.grid, flips, |p, entries| {
            add_change(&mut d, &self.toggled_terms(p, flips, entries, &mut buf), &self.terms[p])
        });
        d
    }

    /// The part of [`State::delta_terms`] of toggling `item` that lies on the pixels `item` shares with
    /// `other`: after a move of `other`, only that part of `item`'s change can have changed.
    pub fn delta_on_shared(&self, item: u32, other: u32) -> TermSums {
        let mut d = [0.0; 4];
        let mut buf = Vec::new();
        let (a, b) = (&self.grid.items[item as usize], &self.grid.items[other as usize]);
        for_shared(a, b, |p, e| {
            add_change(&mut d, &self.toggled_terms(p, &[item], &[Some(e)], &mut buf), &self.terms[p])
        });
        d
    }

    /// Toggles `flips` and updates the entries and terms of the pixels they touch.
    pub fn apply(&mut self, flips: &[u32]) {
        let (mut updates, mut buf) = (Vec::new(), Vec::new());
        for_union(self.grid, flips, |p, entries| updates.push((p, self.toggled_terms(p, flips, entries, &mut buf))));
        for &i in flips {
            let now = !self.selected[i as usize];
            self.selected[i as usize] = now;
            let plane = self.is_plane(i);
            for &(p, e) in &self.grid.items[i as usize] {
                let kept = if plane { &mut self.kept_planes[p as usize] } else { &mut self.kept[p as usize] };
                if now {
                    kept.push(e);
                } else {
                    kept.retain(|x| x.item != i);
                }
                if plane {
                    self.layout[p as usize] = nearest_plane(self.kept_planes[p as usize].iter());
                }
            }
        }
        for (p, new) in updates {
            for t in 0..4 {
                self.sums[t] += f64::from(new[t]) - f64::from(self.terms[p][t]);
            }
            self.terms[p] = new;
        }
    }

    /// The sums recomputed from scratch (for checks).
    #[cfg(test)]
    pub fn full_sums(&self) -> [f64; 4] {
        State::new(self.grid, self.selected.clone(), self.k).sums
    }

    /// The cached sums.
    #[cfg(test)]
    pub fn sums(&self) -> [f64; 4] {
        self.sums
    }
}

/// Adds `new − old`, term by term, to `d`.
#[inline]
fn add_change(d: &mut TermSums, new: &Terms, old: &Terms) {
    for t in 0..4 {
        d[t] += f64::from(new[t]) - f64::from(old[t]);
    }
}

/// Calls `f(p, entries)` once for every pixel `p` touched by any of `flips`
/// (at most two items), in ascending order, with each item's entry there.
fn for_union(grid: &Grid, flips: &[u32], mut f: impl FnMut(usize, &[Option<&Entry>])) {
    let empty: &[(u32, Entry)] = &[];
    let a = flips.first().map_or(empty, |&i| &grid.items[i as usize][..]);
    let b = flips.get(1).map_or(empty, |&i| &grid.items[i as usize][..]);
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        let pa = a.get(i).map_or(u32::MAX, |x| x.0);
        let pb = b.get(j).map_or(u32::MAX, |x| x.0);
        let p = pa.min(pb);
        let ea = (pa == p).then(|| &a[i].1);
        let eb = (pb == p).then(|| &b[j].1);
        i += usize::from(pa == p);
        j += usize::from(pb == p);
        f(p as usize, &[ea, eb][..flips.len().min(2)]);
    }
}

impl Grid {
    /// The number of grid pixels that items `a` and `b` both touch.
    pub fn shared_pixels(&self, a: usize, b: usize) -> usize {
        let mut n = 0;
        for_shared(&self.items[a], &self.items[b], |_, _| n += 1);
        n
    }
}

/// Calls `f(p, entry of a at p)` for every pixel `p` that the entry lists `a` and `b` (by ascending pixel)
/// share, in ascending order. It walks the shorter list and gallops through the longer, so it costs about
/// `min · log(max / min)` steps.
fn for_shared(a: &[(u32, Entry)], b: &[(u32, Entry)], mut f: impl FnMut(usize, &Entry)) {
    let a_shorter = a.len() <= b.len();
    let (short, mut long) = if a_shorter { (a, b) } else { (b, a) };
    for (p, e) in short {
        long = &long[gallop(long, |x| x.0 < *p)..];
        match long.first() {
            Some(x) if x.0 == *p => f(*p as usize, if a_shorter { e } else { &x.1 }),
            Some(_) => {}
            None => return,
        }
    }
}

fn sum_terms(terms: &[Terms]) -> [f64; 4] {
    terms.iter().fold([0.0; 4], |mut s, t| {
        for k in 0..4 {
            s[k] += f64::from(t[k]);
        }
        s
    })
}
