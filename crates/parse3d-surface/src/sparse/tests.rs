use super::*;

#[test]
fn the_symmetric_pattern_has_the_diagonal_and_each_pair_once_both_ways() {
    // Two triangles sharing the edge (1, 2); pairs repeat and come in both orders.
    let pairs = [(0, 1), (1, 2), (2, 0), (2, 1), (1, 3), (3, 2)];
    let m = Csr::symmetric_pattern(5, &pairs);
    assert_eq!(m.stored(), 5 + 2 * 5);
    for r in 0..5u32 {
        assert!(m.slot(r, r).is_some(), "diagonal {r}");
    }
    for (i, j) in [(0, 1), (1, 2), (0, 2), (1, 3), (2, 3)] {
        assert!(m.slot(i, j).is_some() && m.slot(j, i).is_some(), "({i}, {j})");
    }
    assert!(m.slot(0, 3).is_none() && m.slot(4, 0).is_none());
    let upper: Vec<(u32, u32)> = m.upper_entries().map(|(i, j, _)| (i, j)).collect();
    assert_eq!(upper, vec![(0, 1), (0, 2), (1, 2), (1, 3), (2, 3)]);
}

/// The 1-D Laplacian plus a mass on its diagonal, `n` rows, as a `Csr`.
fn chain(n: usize, mass: f64) -> Csr {
    let pairs: Vec<(u32, u32)> = (1..n as u32).map(|i| (i - 1, i)).collect();
    let mut m = Csr::symmetric_pattern(n, &pairs);
    for &(i, j) in &pairs {
        let (ij, ji) = (m.slot(i, j).unwrap_or_default(), m.slot(j, i).unwrap_or_default());
        let (ii, jj) = (m.slot(i, i).unwrap_or_default(), m.slot(j, j).unwrap_or_default());
        let v = m.values_mut();
        v[ij] = -1.0;
        v[ji] = -1.0;
        v[ii] += 1.0;
        v[jj] += 1.0;
    }
    for r in 0..n as u32 {
        let s = m.slot(r, r).unwrap_or_default();
        m.values_mut()[s] += mass;
    }
    m
}

#[test]
fn conjugate_gradients_solve_two_columns_to_the_tolerance() {
    for n in [7, PARALLEL_ROWS + 5] {
        let a = chain(n, 0.05);
        // Known solutions: a ramp and an alternating column.
        let truth: Vec<[f64; 2]> = (0..n).map(|i| [i as f64 / n as f64, if i % 2 == 0 { 1.0 } else { -0.5 }]).collect();
        let mut b = vec![[0.0; 2]; n];
        a.mul(&truth, &mut b);
        let mut x = vec![[0.0; 2]; n];
        let rhs = Rhs { b: &b, reference: column_norms(&b), tol: 1e-10, max_iter: 10 * n };
        let s = pcg(|u, v| a.mul(u, v), &a.diagonal(), &rhs, &mut x);
        assert!(s.residual <= 1e-10, "n {n}: residual {}", s.residual);
        let err = x.iter().zip(&truth).map(|(u, v)| (u[0] - v[0]).abs().max((u[1] - v[1]).abs())).fold(0.0, f64::max);
        assert!(err < 1e-6, "n {n}: error {err}");
    }
}

#[test]
fn the_cpu_specific_solve_matches_the_portable_one_bit_for_bit() {
    let n = 500;
    let a = chain(n, 0.3);
    let b: Vec<[f64; 4]> = (0..n).map(|i| [(i as f64 * 0.37).sin(), (i as f64).sqrt(), 1.0, 0.0]).collect();
    let reference = column_norms(&b);
    let mut portable = vec![[0.0; 4]; n];
    let rhs = Rhs { b: &b, reference, tol: 1e-8, max_iter: 1000 };
    let s = pcg(|u, v| a.mul(u, v), &a.diagonal(), &rhs, &mut portable);
    let mut dispatched = vec![[0.0; 4]; n];
    let t = a.solve(&rhs, &mut dispatched);
    assert!(s.residual <= 1e-8 && s.iterations == t.iterations);
    let bits = |x: &[[f64; 4]]| x.iter().flat_map(|r| r.map(f64::to_bits)).collect::<Vec<_>>();
    assert_eq!(bits(&portable), bits(&dispatched));
}
