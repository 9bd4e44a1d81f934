//! The truncated Gaussian-field energy of one cuboid (the seed's Eq. 6.1 and
//! 6.2) with its analytic gradient.
//!
//! # The energy
//! A cuboid with half-sizes `h = exp(u)`, centre `T` and rotation
//! `R = Rz(θz)·Ry(θy)·Rx(θx)` (world_from_box, CONVENTIONS.md "Oriented
//! cuboids") is represented by the fixed point set `x_p = T + R·(h ⊙ p)`,
//! `p ∈ P`. `P` is the lattice of the centres of the `4 x 4 x 4` cells of
//! the unit cube `[-1, 1]³` ([`unit_cube_samples`]): each point stands for
//! an equal share of the box's volume, so `(V_p/|P|)·Σ_p f(x_p)` is the
//! midpoint rule for `∫_box f`. That makes `V_p`, the box volume `8·h_x h_y
//! h_z`, the volume weight of Eq. 6.1, fixes the samples (the energy is a
//! smooth, deterministic function of the parameters, which L-BFGS needs;
//! random samples would change it between evaluations), and 64 points
//! resolve a box of up to ~8 voxels per side at σ = 2 without paying for
//! more points on the many small boxes.
//!
//! With `Q` the shape's points and `Q⁻` the negative shape (unoccupied
//! space of the bounding box), the energy to maximise is
//! `E = (V_p/|P|)·Σ_p [Σ_{q∈Q} k(|x_p − q|²) − α·Σ_{q∈Q⁻} k(|x_p − q|²)]`
//! (Eq. 6.2; Eq. 6.1 is the `Q` term alone), with
//! `α = clamp(5·|Q|/|Q⁻|, 0.1, 10)` ([`negative_weight`]).
//!
//! # The kernel
//! `k` is the Gaussian `g(s) = exp(−s/σ²)` of the squared distance `s`,
//! truncated at ξ = 0.9: it is cut where `g` has fallen by ξ of its peak
//! (`g = 1 − ξ`, at radius `r = σ·√(−ln(1 − ξ)) ≈ 1.52 σ`), and shifted by
//! its tangent there so that both its value and its slope vanish at `r`:
//! `k(s) = (g(s) − g(r²) − g'(r²)(s − r²)) / k₀` for `s < r²`, 0 beyond, with
//! `k₀` making `k(0) = 1`. The energy is then C¹ in the parameters, and only
//! the points within `r` of a sample count, so an evaluation costs `|P|`
//! neighbour queries and the points near the box, not `|P|·|Q|`.
//!
//! # Two ways to find the neighbours
//! - [`Field::new`] takes any points and finds them with
//!   [`KdTree::within_into`];
//! - [`Field::on_voxels`] takes the labelled voxels of a grid (the parser's
//!   case: its `Q` and `Q⁻` are voxel centres), where the neighbours are an
//!   index box and the Gaussian factorises over the axes. The space beyond
//!   the grid counts as `Q⁻` there. It gives the kd-tree field's energy (the
//!   tests compare them) about 5 times faster at σ = 2, and may merge
//!   voxels into coarser cells for wide kernels (`lattice`'s docs), 17
//!   times faster (BENCHMARKS.md, the criterion bench `primitives`).
//!
//! ```
//! use parse3d_primitives::field::{BoxParams, Field};
//! // A 4 x 4 x 4 block of points, and a box over it.
//! let q: Vec<[f32; 3]> = (0..64).map(|i| [(i % 4) as f32, (i / 4 % 4) as f32, (i / 16) as f32]).collect();
//! let field = Field::new(&q, &[], 2.0).unwrap();
//! let on = BoxParams::from_half_sizes([2.0; 3], [1.5; 3], [0.0; 3]);
//! let off = BoxParams::from_half_sizes([2.0; 3], [9.5; 3], [0.0; 3]);
//! assert!(field.energy(&on) > 10.0 * field.energy(&off).max(1e-9));
//! ```

use nalgebra::{Matrix3, Vector3};
use parse3d_cloud::KdTree;

use crate::PrimitivesError;

mod lattice;

pub use lattice::VoxelLabels;
use lattice::{AxisScratch, Lattice};

/// Where the kernel is truncated: the fall of the Gaussian from its peak.
pub const XI: f64 = 0.9;

/// Samples per axis of the unit-cube lattice (see the module docs).
pub const SAMPLES_PER_AXIS: usize = 4;

/// Number of parameters of a box: 3 log half-sizes, 3 centre, 3 Euler angles.
pub const N_PARAMS: usize = 9;

/// The parameters of one cuboid as the optimiser sees them:
/// `[ln h_x, ln h_y, ln h_z, T_x, T_y, T_z, θ_x, θ_y, θ_z]` (half-sizes `h`,
/// centre `T`, `R = Rz(θz)·Ry(θy)·Rx(θx)`), in the parser's grid units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxParams(pub [f64; N_PARAMS]);

impl BoxParams {
    /// Parameters from half-sizes (> 0), a centre and Euler angles `[θx, θy, θz]`.
    pub fn from_half_sizes(half: [f64; 3], centre: [f64; 3], angles: [f64; 3]) -> Self {
        Self([
            half[0].ln(),
            half[1].ln(),
            half[2].ln(),
            centre[0],
            centre[1],
            centre[2],
            angles[0],
            angles[1],
            angles[2],
        ])
    }

    /// The half-sizes `h = exp(u)`.
    pub fn half_sizes(&self) -> [f64; 3] {
        [self.0[0].exp(), self.0[1].exp(), self.0[2].exp()]
    }

    /// The centre `T`.
    pub fn centre(&self) -> [f64; 3] {
        [self.0[3], self.0[4], self.0[5]]
    }

    /// The Euler angles `[θx, θy, θz]`.
    pub fn angles(&self) -> [f64; 3] {
        [self.0[6], self.0[7], self.0[8]]
    }

    /// The rotation `world_from_box`.
    pub fn rotation(&self) -> Matrix3<f64> {
        rotation_and_derivatives(self.angles()).0
    }

    /// The box volume `V_p = 8·h_x·h_y·h_z`.
    pub fn volume(&self) -> f64 {
        let h = self.half_sizes();
        8.0 * h[0] * h[1] * h[2]
    }
}

/// `Rz(θz)·Ry(θy)·Rx(θx)` for `angles = [θx, θy, θz]`, and its derivatives
/// with respect to `θx`, `θy` and `θz`.
pub fn rotation_and_derivatives(angles: [f64; 3]) -> (Matrix3<f64>, [Matrix3<f64>; 3]) {
    let (sx, cx) = angles[0].sin_cos();
    let (sy, cy) = angles[1].sin_cos();
    let (sz, cz) = angles[2].sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cx, -sx, 0.0, sx, cx);
    let ry = Matrix3::new(cy, 0.0, sy, 0.0, 1.0, 0.0, -sy, 0.0, cy);
    let rz = Matrix3::new(cz, -sz, 0.0, sz, cz, 0.0, 0.0, 0.0, 1.0);
    let drx = Matrix3::new(0.0, 0.0, 0.0, 0.0, -sx, -cx, 0.0, cx, -sx);
    let dry = Matrix3::new(-sy, 0.0, cy, 0.0, 0.0, 0.0, -cy, 0.0, -sy);
    let drz = Matrix3::new(-sz, -cz, 0.0, cz, -sz, 0.0, 0.0, 0.0, 0.0);
    (rz * ry * rx, [rz * ry * drx, rz * dry * rx, drz * ry * rx])
}

/// The fixed sample set of the unit cube `[-1, 1]³`: the centres of its
/// `n x n x n` cells (`n` = [`SAMPLES_PER_AXIS`]); see the module docs for why.
pub fn unit_cube_samples() -> Vec<[f64; 3]> {
    let n = SAMPLES_PER_AXIS;
    let c = |i: usize| (2 * i + 1) as f64 / n as f64 - 1.0;
    (0..n * n * n).map(|i| [c(i / (n * n)), c(i / n % n), c(i % n)]).collect()
}

/// `α = clamp(5·|Q|/|Q⁻|, 0.1, 10)`, the weight of the negative shape in
/// Eq. 6.2 (10 when `Q⁻` is empty).
pub fn negative_weight(positives: usize, negatives: usize) -> f64 {
    if negatives == 0 {
        return 10.0;
    }
    (5.0 * positives as f64 / negatives as f64).clamp(0.1, 10.0)
}

/// The truncated Gaussian kernel of the module docs, as a function of the
/// squared distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kernel {
    sigma2: f64,
    r2: f64,
    floor: f64,
    k0: f64,
    /// `exp(−2/σ²)`: the second ratio of the Gaussian at unit steps.
    step2: f64,
}

impl Kernel {
    /// The kernel of width `sigma` (> 0, grid units).
    pub fn new(sigma: f64) -> Self {
        let sigma2 = sigma * sigma;
        let floor = 1.0 - XI;
        let r2 = -sigma2 * floor.ln();
        let k0 = 1.0 - floor - floor * r2 / sigma2;
        Self { sigma2, r2, floor, k0, step2: (-2.0 / sigma2).exp() }
    }

    /// The truncation radius `r`.
    pub fn radius(&self) -> f64 {
        self.r2.sqrt()
    }

    /// `k(s)` and `dk/ds` at squared distance `s`.
    #[inline]
    pub fn eval(&self, s: f64) -> (f64, f64) {
        if s >= self.r2 {
            return (0.0, 0.0);
        }
        let g = (-s / self.sigma2).exp();
        let k = (g - self.floor + self.floor / self.sigma2 * (s - self.r2)) / self.k0;
        (k, (self.floor - g) / (self.sigma2 * self.k0))
    }
}

/// One side of the field: points and their kd-tree (none when empty).
#[derive(Debug, Clone)]
struct PointSet {
    points: Vec<[f32; 3]>,
    tree: Option<KdTree>,
}

impl PointSet {
    fn new(points: &[[f32; 3]]) -> Result<Self, PrimitivesError> {
        let tree = if points.is_empty() { None } else { Some(KdTree::new(points)?) };
        Ok(Self { points: points.to_vec(), tree })
    }

    /// Adds `Σ k` and `Σ ∇_x k` over the points within the kernel's radius of `x`.
    #[inline]
    fn accumulate(&self, kernel: &Kernel, x: &Vector3<f64>, ids: &mut Vec<u32>, f: &mut f64, g: &mut Vector3<f64>) {
        let Some(tree) = &self.tree else { return };
        tree.within_into([x[0] as f32, x[1] as f32, x[2] as f32], kernel.radius() as f32, ids);
        for &i in ids.iter() {
            let q = self.points[i as usize];
            let d = Vector3::new(x[0] - f64::from(q[0]), x[1] - f64::from(q[1]), x[2] - f64::from(q[2]));
            let (k, dk) = kernel.eval(d.norm_squared());
            *f += k;
            *g += d * (2.0 * dk);
        }
    }
}

/// The field at one sample, `Σ_Q k − α·Σ_{Q⁻} k`, and its gradient.
#[derive(Debug, Clone, Copy)]
struct Sum {
    f: f64,
    g: Vector3<f64>,
}

/// Scratch space of [`Field::energy_and_gradient`], reused across calls so
/// that an evaluation allocates nothing.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    ids: Vec<u32>,
    axes: AxisScratch,
}

/// Where the field's points are: any points (two kd-trees, boxed: a tree
/// is far larger than the voxel variant) or the labelled voxels of a grid.
#[derive(Debug, Clone)]
enum Sets {
    Points {
        positive: Box<PointSet>,
        negative: Box<PointSet>,
    },
    /// The lattice's cells, and the kernel in cell units.
    Voxels(std::sync::Arc<Lattice>, Kernel),
}

/// The field of a shape `Q` and its negative shape `Q⁻` at one kernel width:
/// evaluates Eq. 6.2 and its gradient for any box.
#[derive(Debug, Clone)]
pub struct Field {
    sets: Sets,
    alpha: f64,
    kernel: Kernel,
    samples: Vec<[f64; 3]>,
}

impl Field {
    /// The field of `positive` (`Q`) and `negative` (`Q⁻`, may be empty) at
    /// kernel width `sigma`, with `α` from [`negative_weight`]. The points'
    /// neighbours are found by kd-trees; for voxel centres,
    /// [`Field::on_voxels`] gives the same energy faster.
    ///
    /// # Errors
    /// [`PrimitivesError::Cloud`] for a non-finite point, and
    /// [`PrimitivesError::Core`] with `InvalidParameter` for a `sigma` that
    /// is not finite and > 0.
    pub fn new(positive: &[[f32; 3]], negative: &[[f32; 3]], sigma: f64) -> Result<Self, PrimitivesError> {
        check_sigma(sigma)?;
        Ok(Self {
            sets: Sets::Points {
                positive: Box::new(PointSet::new(positive)?),
                negative: Box::new(PointSet::new(negative)?),
            },
            alpha: negative_weight(positive.len(), negative.len()),
            kernel: Kernel::new(sigma),
            samples: unit_cube_samples(),
        })
    }

    /// The field of the voxel centres of a grid, `Q` and `Q⁻` as `labels`
    /// say, at kernel width `sigma`, with `α` from [`negative_weight`].
    /// The neighbours of a sample are the voxels of an index box, so an
    /// evaluation costs the voxels within the kernel's radius of the box's
    /// samples, as with [`Field::new`], with no tree to walk. With `merge`
    /// above 1, cells of `merge³` voxels stand for their voxels, a
    /// quadrature of the same field at spacing `merge` (the `lattice`
    /// module's docs; [`merge_for`] picks it from `sigma`); 1 (or 0) is exact.
    ///
    /// # Errors
    /// [`PrimitivesError::Core`] with `InvalidParameter` for a `sigma` that
    /// is not finite and > 0.
    pub fn on_voxels(labels: &VoxelLabels, sigma: f64, merge: usize) -> Result<Self, PrimitivesError> {
        check_sigma(sigma)?;
        let lattice = Lattice::new(labels, merge);
        let cell_kernel = Kernel::new(sigma / lattice.merge() as f64);
        Ok(Self {
            alpha: negative_weight(labels.positives(), labels.negatives()),
            sets: Sets::Voxels(std::sync::Arc::new(lattice), cell_kernel),
            kernel: Kernel::new(sigma),
            samples: unit_cube_samples(),
        })
    }

    /// The same sets at another kernel width (> 0; merged voxels stay
    /// merged as they were).
    pub fn with_sigma(&self, sigma: f64) -> Self {
        let sets = match &self.sets {
            Sets::Voxels(lattice, _) => Sets::Voxels(lattice.clone(), Kernel::new(sigma / lattice.merge() as f64)),
            points => points.clone(),
        };
        Self { kernel: Kernel::new(sigma), sets, ..self.clone() }
    }

    /// The same field with the weight of the negative shape set to `alpha`
    /// instead of [`negative_weight`]'s.
    pub fn with_alpha(&self, alpha: f64) -> Self {
        Self { alpha, ..self.clone() }
    }

    /// The weight `α` of the negative shape.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The energy `E` of Eq. 6.2 (to be maximised).
    pub fn energy(&self, params: &BoxParams) -> f64 {
        self.energy_and_gradient(params, &mut Scratch::default()).0
    }

    /// The field and its gradient at `x`.
    #[inline]
    fn at(&self, x: &Vector3<f64>, scratch: &mut Scratch) -> Sum {
        let mut s = Sum { f: 0.0, g: Vector3::zeros() };
        match &self.sets {
            Sets::Points { positive, negative } => {
                let (mut fp, mut gp) = (0.0, Vector3::zeros());
                positive.accumulate(&self.kernel, x, &mut scratch.ids, &mut fp, &mut gp);
                let (mut fn_, mut gn) = (0.0, Vector3::zeros());
                negative.accumulate(&self.kernel, x, &mut scratch.ids, &mut fn_, &mut gn);
                s.f = fp - self.alpha * fn_;
                s.g = gp - gn * self.alpha;
            }
            Sets::Voxels(lattice, kernel) => {
                let m = lattice.merge() as f64;
                lattice.accumulate(kernel, self.alpha, &(x / m), &mut scratch.axes, &mut s);
                s.g /= m;
            }
        }
        s
    }

    /// `E` and `∂E/∂params`; `scratch` is reused across calls.
    pub fn energy_and_gradient(&self, params: &BoxParams, scratch: &mut Scratch) -> (f64, [f64; N_PARAMS]) {
        let h = params.half_sizes();
        let t = Vector3::from(params.centre());
        let (r, dr) = rotation_and_derivatives(params.angles());
        let (mut sum, mut g_t) = (0.0, Vector3::zeros());
        let (mut g_u, mut g_a) = ([0.0; 3], [0.0; 3]);
        for p in &self.samples {
            let b = Vector3::new(h[0] * p[0], h[1] * p[1], h[2] * p[2]);
            let x = t + r * b;
            let Sum { f, g: grad_x } = self.at(&x, scratch);
            sum += f;
            g_t += grad_x;
            for k in 0..3 {
                g_u[k] += grad_x.dot(&r.column(k)) * b[k];
                g_a[k] += grad_x.dot(&(dr[k] * b));
            }
        }
        let scale = params.volume() / self.samples.len() as f64;
        let e = scale * sum;
        let mut g = [0.0; N_PARAMS];
        for k in 0..3 {
            g[k] = e + scale * g_u[k];
            g[3 + k] = scale * g_t[k];
            g[6 + k] = scale * g_a[k];
        }
        (e, g)
    }
}

/// The voxels a side merged into one cell for kernel width `sigma` (voxels):
/// `⌊σ⌋`, at least 1, so the cells are never farther apart than `σ`.
pub fn merge_for(sigma: f64) -> usize {
    if sigma.is_finite() { (sigma.floor() as usize).max(1) } else { 1 }
}

fn check_sigma(sigma: f64) -> Result<(), PrimitivesError> {
    if sigma.is_finite() && sigma > 0.0 {
        Ok(())
    } else {
        Err(PrimitivesError::invalid("field sigma", format!("expected a finite value > 0, found {sigma}")))
    }
}

#[cfg(test)]
mod tests;
