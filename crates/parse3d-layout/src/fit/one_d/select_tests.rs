//! Tests of the selection of [`fit_1d`]: spurious corners lose to the simpler room, real steps stay, short walls
//! merge, and the simplification never adds a corner.

use proptest::prelude::*;

use super::*;
use crate::fit::SelectionParams;
use crate::synth_outputs::{Noise, render_1d};

const W: usize = 1024;

/// Adds to `cor` a corner-like peak (HorizonNet's `0.96^d` target scaled by `height`) at `column`, keeping the
/// higher value per column.
fn add_peak(cor: &mut [f32], column: usize, height: f32) {
    let w = cor.len();
    for (i, v) in cor.iter_mut().enumerate() {
        let d = i.abs_diff(column).min(w - i.abs_diff(column));
        *v = v.max(height * 0.96f32.powi(d as i32));
    }
}

/// Adds to both boundary rows of `bon` a smooth wobble (a raised cosine of `amplitude` radians, half-width
/// `half` columns, centred on `column`): what a network's boundary does along furniture, correlated over many
/// columns.
fn add_wobble(bon: &mut [f32], column: usize, half: usize, amplitude: f32) {
    let w = bon.len() / 2;
    for off in 0..=2 * half {
        let i = (column + w + off - half) % w;
        let x = (off as f32 - half as f32) / half as f32;
        let bump = amplitude * 0.5 * (1.0 + (std::f32::consts::PI * x).cos());
        // Ceiling row then floor row: the wall seen nearer moves both boundaries away from the horizon.
        bon[i] -= bump;
        bon[w + i] += bump;
    }
}

/// A network's outputs rather than white noise: smooth boundaries (no per-column noise), a noisy corner signal and
/// jittered corner columns.
fn smooth(seed: u64) -> Noise {
    Noise { boundary_sigma_rad: 0.0, ..Noise::noisy(seed) }
}

fn box_room() -> Layout {
    Layout::new(vec![[-2.0, -1.5], [3.0, -1.5], [3.0, 2.5], [-2.0, 2.5]], 1.6, 1.2).unwrap()
}

fn l_room() -> Layout {
    let poly = [[-2.0, -1.0], [3.0, -1.0], [3.0, 1.5], [0.5, 1.5], [0.5, 3.0], [-2.0, 3.0]];
    Layout::new(poly.to_vec(), 1.6, 1.1).unwrap()
}

#[test]
fn box_with_a_spurious_weak_peak_on_a_wobble_fits_four_walls() {
    for seed in 0..4 {
        let mut out = render_1d(&box_room(), W, &smooth(seed)).unwrap();
        // The boundary wobbles all around, as a network's does; at one wobble the corner signal has two weak peaks
        // where an alcove would have its corners.
        let shift = 16 * seed as usize;
        for c in (0..W).step_by(128) {
            add_wobble(&mut out.bon, c + 64 + shift, 40, 0.02);
        }
        let col = W / 2 + 64 + shift;
        add_peak(&mut out.cor, col - 30, 0.25);
        add_peak(&mut out.cor, col + 30, 0.25);
        let fit = fit_1d(&out.bon, &out.cor, &Fit1dParams::default()).unwrap();
        assert_eq!(fit.layout.wall_count(), 4, "seed {seed}: {fit:?}");
    }
}

#[test]
fn l_room_whose_boundary_steps_keeps_six_walls() {
    for seed in 0..4 {
        let mut out = render_1d(&l_room(), W, &Noise::noisy(seed)).unwrap();
        // A wobble elsewhere (on the long wall y = −1) makes the residuals correlated; the step still shows.
        add_wobble(&mut out.bon, 40, 25, 0.02);
        let fit = fit_1d(&out.bon, &out.cor, &Fit1dParams::default()).unwrap();
        assert_eq!(fit.layout.wall_count(), 6, "seed {seed}: {fit:?}");
        let area = crate::polygon::signed_area(&fit.layout.floor_xy_m).abs();
        assert!((area - 16.25).abs() < 1.0, "seed {seed}: area {area}");
    }
}

#[test]
fn wall_shorter_than_twenty_centimetres_is_merged() {
    // A 1 m wide, 8 cm deep niche in the wall y = 2.5 (two 8 cm walls), its corners weak in the corner signal, on
    // a boundary that wobbles elsewhere as a network's does: the niche is within the boundary's own errors.
    let poly = [[-2.0, -1.5], [3.0, -1.5], [3.0, 2.5], [0.5, 2.5], [0.5, 2.58], [-0.5, 2.58], [-0.5, 2.5], [-2.0, 2.5]];
    let room = Layout::new(poly.to_vec(), 1.6, 1.2).unwrap();
    for seed in 0..3 {
        let mut out = render_1d(&room, W, &smooth(seed)).unwrap();
        for c in [100, 300, 800] {
            add_wobble(&mut out.bon, c + 20 * seed as usize, 30, 0.015);
        }
        let corners = room.to_corners(W, W / 2).unwrap();
        out.cor.fill(0.0);
        for (k, height) in [0.9, 0.9, 0.9, 0.3, 0.3, 0.3, 0.3, 0.9].into_iter().enumerate() {
            add_peak(&mut out.cor, corners[2 * k][0].round() as usize % W, height);
        }
        let fit = fit_1d(&out.bon, &out.cor, &Fit1dParams::default()).unwrap();
        assert_eq!(fit.layout.wall_count(), 4, "seed {seed}: {fit:?}");
        let shortest = fit.layout.wall_lengths_m().into_iter().fold(f64::INFINITY, f64::min);
        assert!(shortest > 0.2, "seed {seed}: shortest wall {shortest} m");
    }
}

#[test]
fn short_walls_pay_their_cost() {
    let out = render_1d(&box_room(), W, &Noise::clean()).unwrap();
    let params = Fit1dParams::default();
    let fitter = Fitter::new(&out.bon, &out.cor, W, &params).unwrap();
    let scoring = Scoring { tau: 1.0 };
    let cuboid = fitter.best_cuboid().unwrap();
    let cols = cuboid.corner_columns.clone();
    let (base, ..) = fitter.selection_cost(&cuboid.model, &cols, &scoring).unwrap();
    // The same room scored with a short-wall threshold longer than its walls: each of the 4 walls pays.
    let long = Fit1dParams {
        selection: SelectionParams { short_wall_m: 10.0, ..SelectionParams::default() },
        ..Fit1dParams::default()
    };
    let fitter = Fitter::new(&out.bon, &out.cor, W, &long).unwrap();
    let (cost, ..) = fitter.selection_cost(&cuboid.model, &cols, &scoring).unwrap();
    assert!((cost - base - 4.0 * long.selection.short_wall_cost).abs() < 1e-9, "{cost} vs {base}");
}

#[test]
fn correlated_residuals_lengthen_the_correlation_length() {
    let params = Fit1dParams::default();
    let tau = |bon: &[f32], cor: &[f32]| {
        let fitter = Fitter::new(bon, cor, W, &params).unwrap();
        let mut firsts = fitter.first_fits();
        for f in &mut firsts {
            refine(&fitter.pts, &fitter.yw, &mut f.model, params.refine_iterations, fitter.skip, fitter.min_edge);
        }
        fitter.scoring(&firsts).tau
    };
    let out = render_1d(&box_room(), W, &Noise::noisy(3)).unwrap();
    let white = tau(&out.bon, &out.cor);
    assert!(white < 1.5, "white column noise: τ = {white}");
    let out = render_1d(&box_room(), W, &smooth(3)).unwrap();
    let mut bon = out.bon.clone();
    for c in (0..W).step_by(128) {
        add_wobble(&mut bon, c + 64, 40, 0.02);
    }
    let smooth = tau(&bon, &out.cor);
    assert!(smooth > 5.0 && smooth <= 20.0, "wobbling boundary: τ = {smooth}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn simplification_never_adds_corners_and_keeps_a_closed_room(
        sx in 3.0f64..7.0, sy in 3.0f64..7.0, cx in -0.8f64..0.8, cy in -0.8f64..0.8,
        spurious in proptest::collection::vec((0usize..W, 0.05f32..0.6), 0..5), seed in 0u64..100
    ) {
        let room = Layout::new(
            vec![[cx - sx / 2.0, cy - sy / 2.0], [cx + sx / 2.0, cy - sy / 2.0], [cx + sx / 2.0, cy + sy / 2.0],
                [cx - sx / 2.0, cy + sy / 2.0]],
            1.6, 1.2,
        ).unwrap();
        let mut out = render_1d(&room, W, &Noise::noisy(seed)).unwrap();
        for &(c, h) in &spurious {
            add_peak(&mut out.cor, c, h);
        }
        let params = Fit1dParams::default();
        let fitter = Fitter::new(&out.bon, &out.cor, W, &params).unwrap();
        let scoring = Scoring { tau: 1.0 };
        let mut firsts = fitter.first_fits();
        for f in &mut firsts {
            refine(&fitter.pts, &fitter.yw, &mut f.model, params.refine_iterations, fitter.skip, fitter.min_edge);
        }
        for first in firsts {
            let Some(cand) = fitter.refine_count(first, &scoring) else { continue };
            let (k, cost) = (cand.fitted.corner_columns.len(), cand.cost);
            let simple = fitter.simplify(cand, &scoring);
            prop_assert!(simple.fitted.corner_columns.len() <= k);
            prop_assert!(simple.cost <= cost);
            prop_assert!(is_valid(&simple.fitted.model, fitter.min_edge));
        }
        let fit = fit_1d(&out.bon, &out.cor, &params).unwrap();
        prop_assert!(fit.layout.wall_count() >= 4 && fit.layout.wall_count().is_multiple_of(2));
        prop_assert!(parse3d_core::polygon::is_simple_with_min_edge(&fit.layout.floor_xy_m, 1e-3));
    }
}
