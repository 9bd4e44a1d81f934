//! The band-parallel rasteriser behind [`super::render`].
//!
//! A pixel's ray is `(p_j · X_i, q_j · Y_i, s_j)` with per-column tables
//! `X, Y` and per-row factors `p, q, s`: for a pinhole camera
//! `X_i = (i − cx)/fx, Y_i = 1, p = 1, q_j = (j − cy)/fy, s = 1` (so the ray
//! has z = 1 and the ray parameter is the depth z); for an equirectangular
//! camera `X = sin lon, Y = cos lon, p = q = cos lat, s = sin lat` (a unit ray,
//! so the ray parameter is the distance).

use std::f64::consts::{PI, TAU};

use nalgebra::Matrix4;
use parse3d_core::geometry::transform::transform_point;
use parse3d_core::geometry::vec3::{add, cross, dot, from_f32, neg, norm};
use parse3d_core::{Image, TriMesh, equirect};
use rayon::prelude::*;

use super::{Camera, DepthMaps, NO_HIT, RenderOptions};

/// Rows per band (the unit of parallel work).
const BAND: usize = 8;
/// Safety margin of pixel bounding boxes, pixels (coverage itself is exact).
const MARGIN: f64 = 0.5;
/// An empty column range.
const EMPTY: (u16, u16) = (1, 0);

/// Inclusive pixel rows, and up to two inclusive column ranges (two when a
/// panorama triangle crosses the seam; an unused range is [`EMPTY`]).
type PixelBounds = ((u16, u16), [(u16, u16); 2]);

/// One triangle, ready to draw. Edge planes and the supporting plane are
/// sign-normalised so that a ray is inside when all three edge values are
/// `>= 0`, and its parameter is `d / (n · r)` with `n = c0 + c1 + c2`, `d > 0`.
pub(super) struct Setup {
    c: [[f64; 3]; 3],
    d: f64,
    mesh: u32,
    tri: u32,
    flipped: bool,
    rows: (u16, u16),
    cols: [(u16, u16); 2],
}

/// The per-column and per-row ray factors.
pub(super) struct Rays {
    xs: Vec<f64>,
    ys: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    s: Vec<f64>,
    /// For a pinhole camera, each edge value is linear in `i`, so a row's
    /// covered columns lie in a span found from the edges' slopes (see
    /// [`row_span`]).
    linear: Option<LinearColumns>,
}

impl Rays {
    pub(super) fn new(camera: &Camera) -> Self {
        match camera {
            Camera::Pinhole(v) => {
                let c = &v.camera;
                Rays {
                    xs: (0..c.width).map(|i| (i as f64 - c.cx) / c.fx).collect(),
                    ys: vec![1.0; c.width],
                    p: vec![1.0; c.height],
                    q: (0..c.height).map(|j| (j as f64 - c.cy) / c.fy).collect(),
                    s: vec![1.0; c.height],
                    linear: Some(LinearColumns { x0: -c.cx / c.fx, dx: 1.0 / c.fx }),
                }
            }
            Camera::Equirect(v) => {
                let lon: Vec<f64> = (0..v.width).map(|i| equirect::lon_from_px(i as f64, v.width)).collect();
                let lat: Vec<f64> = (0..v.height).map(|j| equirect::lat_from_py(j as f64, v.height)).collect();
                Rays {
                    xs: lon.iter().map(|l| l.sin()).collect(),
                    ys: lon.iter().map(|l| l.cos()).collect(),
                    p: lat.iter().map(|l| l.cos()).collect(),
                    q: lat.iter().map(|l| l.cos()).collect(),
                    s: lat.iter().map(|l| l.sin()).collect(),
                    linear: None,
                }
            }
        }
    }
}

/// A pinhole camera's column table: `X_i = X_0 + i·dX` (up to rounding), `Y_i = 1`, and `p = s = 1` on every row.
#[derive(Debug, Clone, Copy)]
pub(super) struct LinearColumns {
    x0: f64,
    dx: f64,
}

/// The normal of the supporting plane, `c0 + c1 + c2`.
#[inline]
fn plane_normal(c: &[[f64; 3]; 3]) -> [f64; 3] {
    add(add(c[0], c[1]), c[2])
}

/// Inclusive pixel range `[ceil(lo − margin), floor(hi + margin)]` clamped to `0..n`.
#[inline(always)]
fn pixel_range(lo: f64, hi: f64, n: usize) -> Option<(u16, u16)> {
    let a = (lo - MARGIN).ceil().max(0.0);
    let b = (hi + MARGIN).floor().min(n as f64 - 1.0);
    if a.is_nan() || b.is_nan() || a > b {
        return None;
    }
    Some((a as u16, b as u16))
}

/// Pixel rows and columns a pinhole camera may see the triangle in.
#[inline(always)]
fn pinhole_bounds(v: [[f64; 3]; 3], cam: &super::PinholeView) -> Option<PixelBounds> {
    let (near, far) = (cam.near_m, cam.far_m);
    if v.iter().all(|p| p[2] < near) || v.iter().all(|p| p[2] > far) {
        return None;
    }
    let mut poly = [[0.0f64; 3]; 4];
    let mut n = 0;
    for k in 0..3 {
        let (a, b) = (v[k], v[(k + 1) % 3]);
        let (ina, inb) = (a[2] >= near, b[2] >= near);
        if ina {
            poly[n] = a;
            n += 1;
        }
        if ina != inb {
            let t = (near - a[2]) / (b[2] - a[2]);
            poly[n] = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), near];
            n += 1;
        }
    }
    let c = &cam.camera;
    let (mut u0, mut u1, mut v0, mut v1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for p in &poly[..n] {
        let u = c.fx * p[0] / p[2] + c.cx;
        let w = c.fy * p[1] / p[2] + c.cy;
        u0 = u0.min(u);
        u1 = u1.max(u);
        v0 = v0.min(w);
        v1 = v1.max(w);
    }
    let cols = pixel_range(u0, u1, c.width)?;
    let rows = pixel_range(v0, v1, c.height)?;
    Some((rows, [cols, EMPTY]))
}

#[inline]
fn wrap_pos(a: f64) -> f64 {
    let r = a.rem_euclid(TAU);
    if r >= TAU { 0.0 } else { r }
}

/// Pixel rows and columns (up to two column ranges, across the seam) of a
/// spherical triangle in an equirectangular image. `c` are the sign-normalised
/// edge planes (for the pole tests), `v` the camera-frame corners.
fn equirect_bounds(v: [[f64; 3]; 3], c: &[[f64; 3]; 3], w: usize, h: usize) -> Option<PixelBounds> {
    let lonlat = |p: [f64; 3]| equirect::lonlat_from_ray(p);
    let tol = |k: usize| 1e-12 * norm(c[k]);
    let north = (0..3).all(|k| c[k][2] >= -tol(k));
    let south = (0..3).all(|k| -c[k][2] >= -tol(k));
    let mut lat_lo = f64::INFINITY;
    let mut lat_hi = f64::NEG_INFINITY;
    let ll: [(f64, f64); 3] = std::array::from_fn(|k| lonlat(v[k]));
    for &(_, lat) in &ll {
        lat_lo = lat_lo.min(lat);
        lat_hi = lat_hi.max(lat);
    }
    // Latitude extremes inside each edge's great-circle arc.
    let mut arcs = [(0.0f64, 0.0f64); 3];
    for k in 0..3 {
        let (a, b) = (v[k], v[(k + 1) % 3]);
        let m = cross(a, b);
        let mn = norm(m);
        if mn > 0.0 {
            let mh = [m[0] / mn, m[1] / mn, m[2] / mn];
            let q = [-mh[2] * mh[0], -mh[2] * mh[1], 1.0 - mh[2] * mh[2]];
            let qn = norm(q);
            if qn > 1e-12 {
                let q = [q[0] / qn, q[1] / qn, q[2] / qn];
                for top in [q, neg(q)] {
                    if dot(cross(a, top), m) >= 0.0 && dot(cross(top, b), m) >= 0.0 {
                        let lat = top[2].clamp(-1.0, 1.0).asin();
                        lat_lo = lat_lo.min(lat);
                        lat_hi = lat_hi.max(lat);
                    }
                }
            }
        }
        // Longitude interval swept by the arc: increasing when (a x b).z < 0.
        let (la, lb) = (ll[k].0, ll[(k + 1) % 3].0);
        arcs[k] = if m[2] < 0.0 {
            (la, wrap_pos(lb - la))
        } else if m[2] > 0.0 {
            (lb, wrap_pos(la - lb))
        } else {
            let d = wrap_pos(lb - la);
            if d <= PI { (la, d) } else { (lb, TAU - d) }
        };
    }
    if north {
        lat_hi = 0.5 * PI;
    }
    if south {
        lat_lo = -0.5 * PI;
    }
    let rows = pixel_range(equirect::py_from_lat(lat_hi, h), equirect::py_from_lat(lat_lo, h), h)?;
    let full = (0u16, (w - 1) as u16);
    if north || south {
        return Some((rows, [full, EMPTY]));
    }
    // The union of the three arcs is the circle minus one gap between vertex longitudes.
    let mut lons = [wrap_pos(ll[0].0), wrap_pos(ll[1].0), wrap_pos(ll[2].0)];
    lons.sort_by(f64::total_cmp);
    let covered = |x: f64| arcs.iter().any(|&(s, len)| wrap_pos(x - s) <= len);
    let mut gap: Option<(f64, f64)> = None;
    for g in 0..3 {
        let (s, e) = (lons[g], if g == 2 { lons[0] + TAU } else { lons[g + 1] });
        if e - s > 0.0 && !covered(0.5 * (s + e)) {
            if gap.is_some() {
                return Some((rows, [full, EMPTY]));
            }
            gap = Some((s, e - s));
        }
    }
    let Some((gs, glen)) = gap else { return Some((rows, [full, EMPTY])) };
    let start = gs + glen;
    let len = TAU - glen;
    let wf = w as f64;
    let px0 = equirect::px_from_lon(start, w);
    let px1 = px0 + len / TAU * wf;
    let i0 = (px0 - MARGIN).ceil() as i64;
    let i1 = (px1 + MARGIN).floor() as i64;
    let count = i1 - i0 + 1;
    if count <= 0 {
        return None;
    }
    if count >= w as i64 {
        return Some((rows, [full, EMPTY]));
    }
    let s = i0.rem_euclid(w as i64);
    let e = s + count - 1;
    if e < w as i64 {
        Some((rows, [(s as u16, e as u16), EMPTY]))
    } else {
        Some((rows, [(s as u16, (w - 1) as u16), (0, (e - w as i64) as u16)]))
    }
}

/// Triangles `setup` skips by the sign of `d = a · (b × c)` (corners in the
/// camera frame): `d < 0` when the triangle winds counter-clockwise seen from
/// the camera, i.e. faces it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Cull {
    /// None.
    None,
    /// Those with `d > 0`.
    Positive,
    /// Those with `d < 0`.
    Negative,
}

#[inline(always)]
pub(super) fn setup(v: [[f64; 3]; 3], mesh: u32, tri: u32, camera: &Camera, cull: Cull) -> Option<Setup> {
    let [a, b, c] = v;
    let e1 = cross(b, c);
    let mut d = dot(a, e1);
    let culled = match cull {
        Cull::None => false,
        Cull::Positive => d > 0.0,
        Cull::Negative => d < 0.0,
    };
    if culled || d == 0.0 || !d.is_finite() {
        return None;
    }
    let mut e = [cross(a, b), e1, cross(c, a)];
    let flipped = d < 0.0;
    if flipped {
        e = [neg(e[0]), neg(e[1]), neg(e[2])];
        d = -d;
    }
    let (rows, cols) = match camera {
        Camera::Pinhole(view) => pinhole_bounds(v, view)?,
        Camera::Equirect(view) => equirect_bounds(v, &e, view.width, view.height)?,
    };
    Some(Setup { c: e, d, mesh, tri, flipped, rows, cols })
}

/// One mesh as a camera sees it: `mesh` mapped into `camera`'s frame by
/// `camera_from_mesh`, its triangles culled by `cull`.
pub(super) struct Posed<'a> {
    /// The mesh.
    pub mesh: &'a TriMesh,
    /// Its map into the camera frame.
    pub camera_from_mesh: &'a Matrix4<f64>,
    /// The camera.
    pub camera: &'a Camera,
    /// The triangles skipped.
    pub cull: Cull,
}

/// The setups of the triangles of `posed` into `out` (cleared first), with
/// `verts` as the transformed vertices' buffer (its capacity is reused): the
/// per-call work of [`super::DepthScratch`], compiled like [`draw_band`] for
/// the baseline CPU and for AVX2, with bit-identical results.
pub(super) fn setups_into(posed: &Posed<'_>, verts: &mut Vec<[f64; 3]>, out: &mut Vec<Setup>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: `setups_into_avx2` only needs the CPU to have AVX2, checked just above.
        #[allow(unsafe_code)]
        unsafe {
            setups_into_avx2(posed, verts, out)
        };
        return;
    }
    setups_into_portable(posed, verts, out);
}

/// [`setups_into`] compiled for CPUs with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn setups_into_avx2(posed: &Posed<'_>, verts: &mut Vec<[f64; 3]>, out: &mut Vec<Setup>) {
    setups_into_portable(posed, verts, out);
}

/// [`setups_into`]'s body, inlined into each CPU-specific version.
#[inline(always)]
fn setups_into_portable(posed: &Posed<'_>, verts: &mut Vec<[f64; 3]>, out: &mut Vec<Setup>) {
    verts.clear();
    verts.extend(posed.mesh.positions.iter().map(|&p| transform_point(posed.camera_from_mesh, from_f32(p))));
    out.clear();
    for (ti, t) in posed.mesh.triangles.iter().enumerate() {
        let v = [verts[t[0] as usize], verts[t[1] as usize], verts[t[2] as usize]];
        if let Some(s) = setup(v, 0, ti as u32, posed.camera, posed.cull) {
            out.push(s);
        }
    }
}

fn setups(meshes: &[&TriMesh], camera: &Camera) -> Vec<Setup> {
    let camera_from_world = camera.world_from_camera().try_inverse().unwrap_or_else(Matrix4::identity);
    let mut all = Vec::new();
    for (mi, mesh) in meshes.iter().enumerate() {
        let verts: Vec<[f64; 3]> =
            mesh.positions.par_iter().map(|&p| transform_point(&camera_from_world, from_f32(p))).collect();
        let part: Vec<Setup> = mesh
            .triangles
            .par_iter()
            .enumerate()
            .filter_map(|(ti, t)| {
                let v = [verts[t[0] as usize], verts[t[1] as usize], verts[t[2] as usize]];
                setup(v, mi as u32, ti as u32, camera, Cull::None)
            })
            .collect();
        if all.is_empty() {
            all = part;
        } else {
            all.extend(part);
        }
    }
    all
}

/// The z-buffers of one band of rows: `near` holds the nearest ray parameter, `far` (when wanted) the farthest,
/// `win` the setup index of the nearest surface.
pub(super) struct Band<'a> {
    /// The band's nearest parameters, row-major.
    pub near: &'a mut [f32],
    /// The band's farthest parameters, or `None` when only the nearest surface is wanted.
    pub far: Option<&'a mut [f32]>,
    /// The band's winning setup indices.
    pub win: &'a mut [u32],
}

/// What one band draws: the triangles `list` (indices into `setups`) for the
/// band of rows starting at `j0`, `w` pixels wide, with `rays`, keeping ray
/// parameters within `range`.
pub(super) struct BandJob<'a> {
    /// Every triangle's setup.
    pub setups: &'a [Setup],
    /// The setups that reach this band.
    pub list: &'a [u32],
    /// The camera's ray tables.
    pub rays: &'a Rays,
    /// The band's first row.
    pub j0: usize,
    /// The image width.
    pub w: usize,
    /// The ray parameters kept, inclusive.
    pub range: (f64, f64),
}

/// Draws the triangles of `job` into its band's z-buffers ([`Band`]).
///
/// Compiled twice: for the baseline CPU, and with AVX2, which runs wherever the CPU has it. The two give
/// bit-identical buffers (the same IEEE operations, never fused); AVX2 brings SSE4.1's rounding instructions, so
/// the spans' floors and ceilings are single instructions instead of library calls.
pub(super) fn draw_band(job: &BandJob<'_>, band: Band<'_>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: `draw_band_avx2` only needs the CPU to have AVX2, checked just above.
        #[allow(unsafe_code)]
        unsafe {
            draw_band_avx2(job, band)
        };
        return;
    }
    draw_band_portable(job, band);
}

/// [`draw_band`] compiled for CPUs with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn draw_band_avx2(job: &BandJob<'_>, band: Band<'_>) {
    draw_band_portable(job, band);
}

/// [`draw_band`]'s body, inlined into each CPU-specific version.
#[inline(always)]
fn draw_band_portable(job: &BandJob<'_>, band: Band<'_>) {
    match band.far {
        Some(far) => draw_triangles::<true>(job, band.near, far, band.win),
        None => draw_triangles::<false>(job, band.near, &mut [], band.win),
    }
}

/// The rasteriser's loops; `FAR` says whether `far` is kept.
#[inline(always)]
fn draw_triangles<const FAR: bool>(job: &BandJob<'_>, near: &mut [f32], far: &mut [f32], win: &mut [u32]) {
    let BandJob { setups, list, rays, j0, w, range } = *job;
    let rows = near.len() / w;
    let (t_min, t_max) = range;
    for &si in list {
        let s = &setups[si as usize];
        let n = plane_normal(&s.c);
        let r0 = (s.rows.0 as usize).max(j0);
        let r1 = (s.rows.1 as usize).min(j0 + rows - 1);
        let slopes = rays.linear.map(|columns| EdgeSlopes::new(&s.c, columns));
        for j in r0..=r1 {
            let (p, q, z) = (rays.p[j], rays.q[j], rays.s[j]);
            let k0 = [s.c[0][0] * p, s.c[0][1] * q, s.c[0][2] * z];
            let k1 = [s.c[1][0] * p, s.c[1][1] * q, s.c[1][2] * z];
            let k2 = [s.c[2][0] * p, s.c[2][1] * q, s.c[2][2] * z];
            let kn = [n[0] * p, n[1] * q, n[2] * z];
            let row = (j - j0) * w;
            for &cols in &s.cols {
                let Some((c0, c1)) = row_span(slopes.as_ref(), [k0, k1, k2], cols) else { continue };
                for i in c0..=c1 {
                    let (x, y) = (rays.xs[i], rays.ys[i]);
                    if k0[0] * x + k0[1] * y + k0[2] < 0.0
                        || k1[0] * x + k1[1] * y + k1[2] < 0.0
                        || k2[0] * x + k2[1] * y + k2[2] < 0.0
                    {
                        continue;
                    }
                    let t = s.d / (kn[0] * x + kn[1] * y + kn[2]);
                    if !(t >= t_min && t <= t_max && t.is_finite()) {
                        continue;
                    }
                    let tf = t as f32;
                    let k = row + i;
                    if tf < near[k] {
                        near[k] = tf;
                        win[k] = si;
                    }
                    if FAR && tf > far[k] {
                        far[k] = tf;
                    }
                }
            }
        }
    }
}

/// For a pinhole camera, each edge value along a row is `a·i + b` in the
/// column `i`, with the slope `a` the same on every row ([`LinearColumns`]
/// has `p = 1`); its reciprocal is taken once per triangle.
struct EdgeSlopes {
    columns: LinearColumns,
    a: [f64; 3],
    inv_a: [f64; 3],
}

impl EdgeSlopes {
    #[inline(always)]
    fn new(c: &[[f64; 3]; 3], columns: LinearColumns) -> Self {
        let a = [c[0][0] * columns.dx, c[1][0] * columns.dx, c[2][0] * columns.dx];
        Self { columns, a, inv_a: [1.0 / a[0], 1.0 / a[1], 1.0 / a[2]] }
    }
}

/// The columns of `cols` (inclusive) a row may cover: all of them for a
/// general camera; for a pinhole one (`slopes`), those where each edge value
/// `a·i + b` (`b = k[0]·X_0 + k[1] + k[2]`) can be `>= 0`, widened by a pixel
/// on each side so that rounding (of the bound, and of its product with the
/// slope's reciprocal) never drops a pixel the exact per-pixel test would
/// keep. `None` when no column can be covered.
#[inline(always)]
fn row_span(slopes: Option<&EdgeSlopes>, k: [[f64; 3]; 3], cols: (u16, u16)) -> Option<(usize, usize)> {
    let (mut lo, mut hi) = (f64::from(cols.0), f64::from(cols.1));
    if let Some(sl) = slopes {
        for (e, k) in k.iter().enumerate() {
            let (a, b) = (sl.a[e], k[0] * sl.columns.x0 + k[1] + k[2]);
            if a > 0.0 {
                lo = lo.max((-b * sl.inv_a[e]).floor() - 1.0);
            } else if a < 0.0 {
                hi = hi.min((-b * sl.inv_a[e]).ceil() + 1.0);
            } else if b < 0.0 {
                return None;
            }
        }
    }
    (lo <= hi).then_some((lo as usize, hi as usize))
}

pub(super) fn render(meshes: &[&TriMesh], camera: &Camera, options: RenderOptions) -> DepthMaps {
    let (w, h) = camera.size();
    let setups = setups(meshes, camera);
    // Bin setups by band (counting sort, triangle order kept for determinism).
    let nb = h.div_ceil(BAND);
    let mut start = vec![0usize; nb + 1];
    for s in &setups {
        for b in s.rows.0 as usize / BAND..=s.rows.1 as usize / BAND {
            start[b + 1] += 1;
        }
    }
    for b in 0..nb {
        start[b + 1] += start[b];
    }
    let mut fill = start.clone();
    let mut lists = vec![0u32; start[nb]];
    for (si, s) in setups.iter().enumerate() {
        for b in s.rows.0 as usize / BAND..=s.rows.1 as usize / BAND {
            lists[fill[b]] = si as u32;
            fill[b] += 1;
        }
    }
    let rays = Rays::new(camera);
    let range = camera.range();
    let mut near = vec![f32::INFINITY; w * h];
    let mut far = vec![f32::NEG_INFINITY; w * h];
    let mut win = vec![NO_HIT; w * h];
    near.par_chunks_mut(BAND * w)
        .zip(far.par_chunks_mut(BAND * w))
        .zip(win.par_chunks_mut(BAND * w))
        .enumerate()
        .for_each(|(b, ((zn, zf), wi))| {
            let job =
                BandJob { setups: &setups, list: &lists[start[b]..start[b + 1]], rays: &rays, j0: b * BAND, w, range };
            draw_band(&job, Band { near: zn, far: Some(zf), win: wi });
        });
    let hit = |k: usize| win[k] != NO_HIT;
    let depth: Vec<f32> = (0..w * h).into_par_iter().map(|k| if hit(k) { near[k] } else { 0.0 }).collect();
    let far_d: Vec<f32> = (0..w * h).into_par_iter().map(|k| if hit(k) { far[k] } else { 0.0 }).collect();
    let instance: Vec<u32> =
        win.par_iter().map(|&s| if s == NO_HIT { NO_HIT } else { setups[s as usize].mesh }).collect();
    let triangle = options.triangle_ids.then(|| {
        let t: Vec<u32> = win.par_iter().map(|&s| if s == NO_HIT { NO_HIT } else { setups[s as usize].tri }).collect();
        image(w, h, 1, t)
    });
    let normal = options.normals.then(|| {
        let mut out = vec![0.0f32; 3 * w * h];
        out.par_chunks_mut(3).zip(win.par_iter()).for_each(|(o, &s)| {
            if s != NO_HIT {
                let st = &setups[s as usize];
                let n = plane_normal(&st.c);
                let l = norm(n) * if st.flipped { -1.0 } else { 1.0 };
                o.copy_from_slice(&[(n[0] / l) as f32, (n[1] / l) as f32, (n[2] / l) as f32]);
            }
        });
        image(w, h, 3, out)
    });
    DepthMaps {
        depth_m: image(w, h, 1, depth),
        far_depth_m: image(w, h, 1, far_d),
        instance: image(w, h, 1, instance),
        triangle,
        normal,
    }
}

/// Wraps a buffer whose length is `w * h * c` by construction.
fn image<T: Copy + Default>(w: usize, h: usize, c: usize, data: Vec<T>) -> Image<T> {
    Image::from_vec(w, h, c, data).unwrap_or_else(|_| Image::new(w, h, c))
}

#[cfg(test)]
mod tests;
