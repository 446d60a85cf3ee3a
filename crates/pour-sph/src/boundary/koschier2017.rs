//! Density maps of Koschier & Bender 2017, "Density maps for improved SPH boundary
//! handling" (SCA 2017): the boundary's share of a liquid particle's density as a field
//! precomputed in the solid's own frame,
//!
//!   ρ̂_B(x) = ∫ γ(y) W(x − y) dy,   ρ̂_i = Σ_j V W_ij + ρ̂_B(x_i),
//!
//! with γ = 1 in the material and 0 outside. Its gradient ∇ρ̂_B takes the place of
//! Σ_b V_b ∇W_ib of boundary particles in DFSPH's factor, its pressure term and its
//! density rate, where the wall's own velocity enters as (v_i − v_B)·∇ρ̂_B. A moving
//! solid carries its map: the particle is taken into the solid's frame, so any shape
//! in any pose costs one interpolation per solid within reach.
//!
//! How we compute it (ours, not the paper's cubic Lagrange grid): on a grid of spacing
//! h/4 in the solid's frame, γ is sampled from the material's signed distance φ with a
//! linear ramp across one cell (the cell's share of material for a flat surface),
//! γ = clamp(½ − (φ + δ)/Δ, 0, 1); the map and its gradient at each node are the
//! discrete convolutions Σ_m γ_m W(x_n − x_m) / Σ_m W(x_n − x_m) (and ∇W), normalised
//! so that a node deep in the material has exactly 1; between nodes both are
//! interpolated trilinearly. A plane (a floor, a wall of the domain) has the exact
//! profile P(d) = ∫_{d+δ}^{h} w(u) du of its distance d, with w(u) = 2π ∫_{|u|}^{h}
//! W(r) r dr the kernel's planar marginal.
//!
//! The offset δ (our calibration): the surface the density sees is moved δ into the
//! material so that the first layer of a cubic lattice of spacing s resting against a
//! flat wall (its centres s/2 from the wall) has ρ̂ = 1 exactly, as inside the liquid:
//! 1 − Σ_lattice V W = P(s/2). Particles closer to the wall than s/2 are then
//! compressed (ρ̂ grows by ≈ 0.3 between s/2 and the surface), so the pressure solve
//! keeps them off it by itself.
//!
//! The first moment (ours, for the walls' pressure): besides ρ̂_B and ∇ρ̂_B each map
//! holds, in the same frame and on the same nodes,
//!
//!   M(x) = ∫ γ(y) (y − x) ⊗ ∇W(x − y) dy,
//!
//! so that a wall pressure varying linearly in the wall, κ_b(y) = κ_i + g·(y − x_i), has
//! the force ∫ γ κ_b ∇W = κ_i ∇ρ̂_B + Mᵀg: one more interpolation (g taken into the
//! solid's frame, so a moving solid carries its map; the wall's own acceleration, which
//! Adami, Hu & Adams 2012 subtract from g, is left out: our solids turn slowly). Deep in
//! the material M is the identity; a plane's is diagonal, diag(m_t, m_t, m_n) in its
//! frame, with m_t = P (by parts in the tangential direction) and m_n from the kernel in
//! spherical shells ([`PlaneProfile::moment_at`]). On a grid it is the discrete
//! convolution, normalised to the identity deep in the material.

use super::{BoundarySample, FluidBoundary};
use crate::kernel::CubicSpline;
use crate::math::{Aabb, Real, Vec3};
use crate::solid::{Shape, Solid, SolidState};
use rayon::prelude::*;

/// Sub-intervals per support radius of the plane profile's table.
const PROFILE_STEPS: usize = 512;

/// The boundary's density share ρ̂_B and its gradient at a point (local frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MapSample {
    /// ρ̂_B (dimensionless: density over ρ0).
    pub density_hat: Real,
    /// ∇ρ̂_B (1/m).
    pub gradient: Vec3,
    /// The first moment M = ∫ γ(y) (y − x) ⊗ ∇W(x − y) dy by rows: `moment[a]` is
    /// ∫ γ (y − x)_a ∇W dy (dimensionless; the identity deep in the material).
    pub moment: [Vec3; 3],
}

/// ρ̂_B of a half-space against the signed distance d (m): a table over [−h, h].
#[derive(Clone, Debug)]
pub struct PlaneProfile {
    h: Real,
    /// (P, dP/dd) at d = −h + k·2h/steps.
    table: Vec<(Real, Real)>,
    /// The moment's (normal m_n, tangential m_t) diagonal at the same d.
    moments: Vec<(Real, Real)>,
}

impl PlaneProfile {
    /// The profile of the kernel `kernel` for a surface moved `offset` (m) into the
    /// material.
    pub fn new(kernel: &CubicSpline, offset: Real) -> Self {
        let h = kernel.h as f64;
        // w(u) = 2π ∫_{|u|}^{h} W(r) r dr, by the midpoint rule on a fine grid.
        let fine = 4 * PROFILE_STEPS;
        let marginal = |u: f64| -> f64 {
            let a = u.abs();
            if a >= h {
                return 0.0;
            }
            let dr = (h - a) / fine as f64;
            (0..fine)
                .map(|k| {
                    let r = a + (k as f64 + 0.5) * dr;
                    kernel.value(r as Real) as f64 * r * dr
                })
                .sum::<f64>()
                * std::f64::consts::TAU
        };
        // P(d) = ∫_{d+δ}^{h} w(u) du: the half-space's share at distance d + δ.
        let steps = 2 * PROFILE_STEPS;
        let dd = 2.0 * h / steps as f64;
        let delta = offset as f64;
        let value = |d: f64| plane_share(kernel, (d + delta) as Real) as f64;
        let table = (0..=steps)
            .into_par_iter()
            .map(|k| {
                let d = -h + k as f64 * dd;
                (value(d) as Real, -marginal(d + delta) as Real)
            })
            .collect();
        let moments = (0..=steps)
            .into_par_iter()
            .map(|k| {
                let (n, t) = plane_moment(kernel, (-h + k as f64 * dd + delta) as Real);
                (n, t)
            })
            .collect();
        Self {
            h: kernel.h,
            table,
            moments,
        }
    }

    /// The moment's diagonal (m_n, m_t) at signed distance `d` (m): M = diag(m_t, m_t,
    /// m_n) in the plane's frame; the identity below the table, zero above.
    #[inline]
    pub fn moment_at(&self, d: Real) -> (Real, Real) {
        let steps = self.moments.len() - 1;
        let f = (d + self.h) / (2.0 * self.h) * steps as Real;
        if f <= 0.0 {
            return self.moments[0];
        }
        if f >= steps as Real {
            return (0.0, 0.0);
        }
        let k = f as usize;
        let t = f - k as Real;
        let (a, b) = (self.moments[k], self.moments[k + 1]);
        (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
    }

    /// (P(d), dP/dd) at signed distance `d` (m), linear between table entries; 1 and 0
    /// beyond the ends.
    #[inline]
    pub fn at(&self, d: Real) -> (Real, Real) {
        let steps = self.table.len() - 1;
        let f = (d + self.h) / (2.0 * self.h) * steps as Real;
        if f <= 0.0 {
            return (self.table[0].0, self.table[0].1);
        }
        if f >= steps as Real {
            return (0.0, 0.0);
        }
        let k = f as usize;
        let t = f - k as Real;
        let (a, b) = (self.table[k], self.table[k + 1]);
        (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
    }
}

/// The offset δ (m) for which the first layer of a cubic lattice of spacing `s` against
/// a flat wall has ρ̂ = 1 (module docs), by bisection.
pub fn wall_offset(kernel: &CubicSpline, s: Real) -> Real {
    let reach = (kernel.h / s).ceil() as i32 + 1;
    let v = (s * s * s) as f64;
    let x0 = Vec3::new(0.0, 0.0, 0.5 * s);
    let mut fluid = 0.0f64;
    for i in -reach..=reach {
        for j in -reach..=reach {
            for l in 0..=reach {
                let x = Vec3::new(i as Real, j as Real, l as Real + 0.5) * s;
                fluid += v * kernel.value((x0 - x).length()) as f64;
            }
        }
    }
    let target = (1.0 - fluid).max(0.0) as Real;
    let (mut lo, mut hi) = (-0.5 * s, kernel.h);
    // P(s/2) falls as δ grows: coarse profiles are enough for the bisection.
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        let p = plane_share(kernel, 0.5 * s + mid);
        if p > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// ∫_{u0}^{h} w(u) du: the share of a half-space whose surface is `u0` (m) away.
fn plane_share(kernel: &CubicSpline, u0: Real) -> Real {
    let h = kernel.h as f64;
    let u0 = (u0 as f64).max(-h);
    // In spherical shells: the cap of each shell beyond the plane.
    let n = 2000;
    let dr = h / n as f64;
    let mut sum = 0.0;
    for k in 0..n {
        let r = (k as f64 + 0.5) * dr;
        // Fraction of the sphere of radius r beyond the plane at distance u0.
        let frac = if u0 >= r {
            0.0
        } else if u0 <= -r {
            1.0
        } else {
            0.5 * (1.0 - u0 / r)
        };
        sum += frac * 4.0 * std::f64::consts::PI * r * r * kernel.value(r as Real) as f64 * dr;
    }
    sum as Real
}

/// The first moment of a half-space whose surface is `u0` (m) away (below): with
/// u = y − x, M = −∫_{u_z < −u0} u ⊗ u W'(|u|)/|u| du is diagonal; in spherical shells,
/// with c = clamp(−u0/r, −1, 1) the cosine bounding the cap,
///
///   m_n = −∫ W'(r) r³ 2π (1 + c³)/3 dr,   m_t = −∫ W'(r) r³ π [(1 + c) − (1 + c³)/3] dr,
///
/// (m_n, m_t) = (1, 1) for the whole space (−∫ W' r³ 4π/3 dr = ∫ 4π r² W dr = 1) and
/// (½, ½) at the surface.
fn plane_moment(kernel: &CubicSpline, u0: Real) -> (Real, Real) {
    let h = kernel.h as f64;
    let u0 = u0 as f64;
    let n = 2000;
    let dr = h / n as f64;
    let (mut normal, mut tangential) = (0.0f64, 0.0f64);
    for k in 0..n {
        let r = (k as f64 + 0.5) * dr;
        let c = (-u0 / r).clamp(-1.0, 1.0);
        let dw = kernel.gradient(Vec3::new(r as Real, 0.0, 0.0), r as Real).x as f64;
        let w = -dw * r * r * r * dr;
        normal += w * std::f64::consts::TAU * (1.0 + c * c * c) / 3.0;
        tangential += w * std::f64::consts::PI * ((1.0 + c) - (1.0 + c * c * c) / 3.0);
    }
    (normal as Real, tangential as Real)
}

/// Values per grid node: ρ̂_B, ∇ρ̂_B and the nine of the moment.
const NODE: usize = 13;

/// A density map on a grid in a solid's frame.
#[derive(Clone, Debug)]
pub struct GridMap {
    origin: Vec3,
    inv_cell: Real,
    dims: [usize; 3],
    /// (ρ̂_B, ∇ρ̂_B, the moment's rows M_x·, M_y·, M_z·) per node, x fastest; shared, not
    /// copied, by copies of a simulation (it never changes once built).
    nodes: std::sync::Arc<[[Real; NODE]]>,
    bounds: Aabb,
}

impl GridMap {
    /// The grid's cell edge over the support radius.
    const CELL_PER_H: Real = 0.25;

    /// How far beyond the material's box (`bounds` of [`Self::new`]) the grid reaches
    /// (m), for support radius `h`: one support and two cells.
    pub fn reach_m(h: Real) -> Real {
        h + 2.0 * Self::CELL_PER_H * h
    }

    /// The map of `shape` (bounded) for `kernel`, its surface moved `offset` (m) in.
    pub fn new(shape: &Shape, bounds: Aabb, kernel: &CubicSpline, offset: Real) -> Self {
        let h = kernel.h;
        let cell = Self::CELL_PER_H * h;
        let reach = 4i32;
        let b = bounds.padded(Self::reach_m(h));
        let size = b.size();
        let dims = [0, 1, 2].map(|a| (size[a] / cell).ceil() as usize + 1);
        let [nx, ny, nz] = dims;
        let node = |i: usize, j: usize, k: usize| {
            b.min + Vec3::new(i as Real, j as Real, k as Real) * cell
        };
        // Material distance and share at every node.
        let phi: Vec<Real> = (0..nx * ny * nz)
            .into_par_iter()
            .map(|n| {
                let (i, j, k) = (n % nx, (n / nx) % ny, n / (nx * ny));
                shape.material_sdf(node(i, j, k))
            })
            .collect();
        let gamma: Vec<Real> = phi
            .par_iter()
            .map(|&p| (0.5 - (p + offset) / cell).clamp(0.0, 1.0))
            .collect();
        // The stencil: offsets within the support, with W and ∇W (of x_n − x_m).
        let mut stencil = Vec::new();
        let (mut full, mut full_moment) = (0.0f64, 0.0f64);
        for dk in -reach..=reach {
            for dj in -reach..=reach {
                for di in -reach..=reach {
                    let r = Vec3::new(di as Real, dj as Real, dk as Real) * cell;
                    let len = r.length();
                    let w = kernel.value(len);
                    if w > 0.0 {
                        full += w as f64;
                        // r is x_m − x_n: the gradient at x_n is ∇W(x_n − x_m).
                        let grad = kernel.gradient(-r, len);
                        full_moment += (r.z * grad.z) as f64;
                        stencil.push((di, dj, dk, w, grad, r));
                    }
                }
            }
        }
        let norm = (1.0 / full) as Real;
        // The moment normalised as the density: the identity deep in the material.
        let norm_moment = (1.0 / full_moment) as Real;
        let band = Self::reach_m(h);
        let nodes: Vec<[Real; NODE]> = (0..nx * ny * nz)
            .into_par_iter()
            .map(|n| {
                let p = phi[n];
                if p > band {
                    return [0.0; NODE];
                }
                if p < -band {
                    let mut deep = [0.0; NODE];
                    (deep[0], deep[4], deep[8], deep[12]) = (1.0, 1.0, 1.0, 1.0);
                    return deep;
                }
                let (i, j, k) = (
                    (n % nx) as i32,
                    ((n / nx) % ny) as i32,
                    (n / (nx * ny)) as i32,
                );
                let (mut v, mut g) = (0.0, Vec3::ZERO);
                let mut moment = [Vec3::ZERO; 3];
                for &(di, dj, dk, w, grad, r) in &stencil {
                    let (a, b2, c) = (i + di, j + dj, k + dk);
                    // Outside the grid is beyond the band: no material.
                    if a < 0 || b2 < 0 || c < 0 {
                        continue;
                    }
                    let (a, b2, c) = (a as usize, b2 as usize, c as usize);
                    if a >= nx || b2 >= ny || c >= nz {
                        continue;
                    }
                    let s = gamma[a + nx * (b2 + ny * c)];
                    if s > 0.0 {
                        v += s * w;
                        g += grad * s;
                        moment[0] += grad * (s * r.x);
                        moment[1] += grad * (s * r.y);
                        moment[2] += grad * (s * r.z);
                    }
                }
                let g = g * norm;
                let [mx, my, mz] = moment.map(|m| m * norm_moment);
                [
                    v * norm,
                    g.x,
                    g.y,
                    g.z,
                    mx.x,
                    mx.y,
                    mx.z,
                    my.x,
                    my.y,
                    my.z,
                    mz.x,
                    mz.y,
                    mz.z,
                ]
            })
            .collect();
        Self {
            origin: b.min,
            inv_cell: 1.0 / cell,
            dims,
            nodes: nodes.into(),
            bounds: b,
        }
    }

    /// Number of grid nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The map at local point `p`, trilinear; zero outside the grid.
    #[inline]
    pub fn at(&self, p: Vec3) -> MapSample {
        if !self.bounds.contains(p) {
            return MapSample::default();
        }
        let f = (p - self.origin) * self.inv_cell;
        let [nx, ny, nz] = self.dims;
        let i = (f.x as usize).min(nx - 2);
        let j = (f.y as usize).min(ny - 2);
        let k = (f.z as usize).min(nz - 2);
        let t = f - Vec3::new(i as Real, j as Real, k as Real);
        let mut out = [0.0; NODE];
        for (dk, wz) in [(0, 1.0 - t.z), (1, t.z)] {
            for (dj, wy) in [(0, 1.0 - t.y), (1, t.y)] {
                let row = nx * (j + dj + ny * (k + dk));
                let w = wz * wy;
                let (a, b) = (self.nodes[row + i], self.nodes[row + i + 1]);
                for c in 0..NODE {
                    out[c] += w * (a[c] * (1.0 - t.x) + b[c] * t.x);
                }
            }
        }
        MapSample {
            density_hat: out[0],
            gradient: Vec3::new(out[1], out[2], out[3]),
            moment: [
                Vec3::new(out[4], out[5], out[6]),
                Vec3::new(out[7], out[8], out[9]),
                Vec3::new(out[10], out[11], out[12]),
            ],
        }
    }
}

/// A solid's density map: a plane's exact profile or a grid.
#[derive(Clone, Debug)]
pub enum DensityMap {
    /// A half-space z < 0 (local).
    Plane(PlaneProfile),
    /// A bounded shape.
    Grid(GridMap),
}

impl DensityMap {
    /// ρ̂_B and its gradient at local point `p`.
    #[inline]
    pub fn at(&self, p: Vec3) -> MapSample {
        match self {
            DensityMap::Plane(profile) => {
                let (value, slope) = profile.at(p.z);
                let (normal, tangential) = profile.moment_at(p.z);
                MapSample {
                    density_hat: value,
                    gradient: Vec3::new(0.0, 0.0, slope),
                    moment: [
                        Vec3::new(tangential, 0.0, 0.0),
                        Vec3::new(0.0, tangential, 0.0),
                        Vec3::new(0.0, 0.0, normal),
                    ],
                }
            }
            DensityMap::Grid(grid) => grid.at(p),
        }
    }
}

/// Every solid's density map, posed: the boundary of the DFSPH presets.
#[derive(Clone, Debug)]
pub struct DensityMaps {
    maps: Vec<DensityMap>,
    /// How far from the box of its solid's material ([`crate::solid::MaterialBound`]) each
    /// map can be non-zero (m): a plane's profile ends at h, a grid at its own box
    /// ([`GridMap::reach_m`]).
    reach_m: Vec<Real>,
    states: Vec<SolidState>,
    contact_share: Real,
    /// Gravity (world, m/s²).
    gravity: Vec3,
}

impl DensityMaps {
    /// The maps of `solids` for `kernel` and rest spacing `spacing` (m), posed at
    /// `states`, with `gravity` (world, m/s²) for the walls' pressure rise.
    pub fn new(
        solids: &[Solid],
        states: &[SolidState],
        kernel: &CubicSpline,
        spacing: Real,
        gravity: Vec3,
    ) -> Self {
        let offset = wall_offset(kernel, spacing);
        // One profile for every plane (the domain has five): each costs ≈ 0.26 G
        // instructions to tabulate, most of a small scene's set-up.
        let plane = PlaneProfile::new(kernel, offset);
        let maps: Vec<DensityMap> = solids
            .iter()
            .map(|s| match s.shape.local_bounds() {
                None => DensityMap::Plane(plane.clone()),
                Some(bounds) => DensityMap::Grid(GridMap::new(&s.shape, bounds, kernel, offset)),
            })
            .collect();
        let reach_m = maps
            .iter()
            .map(|m| match m {
                DensityMap::Plane(_) => kernel.h,
                // The grid's box, turned with its solid, lies within √3 times its
                // padding of the material's box.
                DensityMap::Grid(_) => 3.0f32.sqrt() * GridMap::reach_m(kernel.h),
            })
            .collect();
        Self {
            maps,
            reach_m,
            states: states.to_vec(),
            contact_share: plane.at(0.5 * spacing).0,
            gravity,
        }
    }

    /// Poses the maps (one state per solid, in the solids' order).
    pub fn set_states(&mut self, states: &[SolidState]) {
        self.states.clear();
        self.states.extend_from_slice(states);
    }

    /// Number of grid nodes over all maps (memory: 52 bytes each).
    pub fn node_count(&self) -> usize {
        self.maps
            .iter()
            .map(|m| match m {
                DensityMap::Plane(_) => 0,
                DensityMap::Grid(g) => g.node_count(),
            })
            .sum()
    }
}

impl FluidBoundary for DensityMaps {
    fn rest_contact_share(&self) -> Real {
        self.contact_share
    }

    #[inline]
    fn sample(&self, x: Vec3) -> BoundarySample {
        let mut out = BoundarySample::default();
        for ((map, state), &reach) in self.maps.iter().zip(&self.states).zip(&self.reach_m) {
            if state.bound.beyond(x, reach) {
                continue;
            }
            let pose = &state.pose;
            let s = map.at(pose.to_local(x));
            if s.density_hat <= 0.0 && s.gradient == Vec3::ZERO {
                continue;
            }
            let gradient = pose.rotate(s.gradient);
            out.density_hat += s.density_hat;
            out.gradient += gradient;
            // Mᵀg in the solid's frame, back in the world.
            let g = pose.unrotate(self.gravity);
            let [mx, my, mz] = s.moment;
            out.pressure_rise += pose.rotate(mx * g.x + my * g.y + mz * g.z);
            if !state.velocity.is_zero() {
                out.flux_per_s += state.velocity.at(pose, x).dot(gradient);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_half_space_has_half_the_identity_as_its_moment_at_its_surface() {
        let k = CubicSpline::new(0.04);
        let (n, t) = plane_moment(&k, -k.h);
        assert!((n - 1.0).abs() < 1e-3 && (t - 1.0).abs() < 1e-3, "{n} {t}");
        let (n, t) = plane_moment(&k, 0.0);
        assert!((n - 0.5).abs() < 1e-3 && (t - 0.5).abs() < 1e-3, "{n} {t}");
        assert_eq!(plane_moment(&k, k.h), (0.0, 0.0));
        // The tangential diagonal is the share itself; the normal one falls off slower.
        for u in [0.1, 0.25, 0.5, 0.75] {
            let (n, t) = plane_moment(&k, u * k.h);
            let p = plane_share(&k, u * k.h);
            assert!((t - p).abs() < 2e-3, "{u}: {t} vs {p}");
            assert!(n > t, "{u}: {n} {t}");
        }
    }

    /// The map of a cube vessel 0.4 m wide and 0.3 m deep, its floor's top at 0.03 m and
    /// a side wall's inner face at y = −0.2 m.
    fn cube_map(k: &CubicSpline, offset: Real) -> (Shape, GridMap) {
        let v = crate::vessel::Vessel {
            shape: crate::vessel::VesselShape::Cube {
                width_m: 0.4,
                height_m: 0.3,
            },
            position_m: Vec3::ZERO,
            wall_thickness_m: 0.03,
        };
        let shape = Shape::Vessel(v);
        let map = GridMap::new(&shape, v.bounds(), k, offset);
        (shape, map)
    }

    #[test]
    fn a_grid_has_the_moment_of_a_plane_over_a_floor_and_beside_a_wall() {
        let s = 0.02;
        let k = CubicSpline::new(2.0 * s);
        let d = wall_offset(&k, s);
        let plane = PlaneProfile::new(&k, d);
        let (_, grid) = cube_map(&k, d);
        // At a layer's centre (s/2) and beyond within 0.03; a quarter spacing from the
        // wall within 0.07 (4 nodes per h resolve the kernel's gradient coarsely there;
        // the grid's ρ̂_B is 0.02 off the plane's there too).
        for (z, tolerance) in [(0.25, 0.07), (0.5, 0.03), (1.0, 0.03)] {
            // Over the floor (its top at 0.03 m), and beside the wall at y = −0.2 m.
            let (n, t) = plane.moment_at(z * s);
            let floor = grid.at(Vec3::new(0.0, 0.0, 0.03 + z * s));
            let side = grid.at(Vec3::new(0.0, -0.2 + z * s, 0.1));
            for (m, normal) in [(floor.moment, 2), (side.moment, 1)] {
                for (a, row) in m.iter().enumerate() {
                    for (b, &got) in row.to_array().iter().enumerate() {
                        let want = match (a == b, a == normal) {
                            (false, _) => 0.0,
                            (true, true) => n,
                            (true, false) => t,
                        };
                        assert!(
                            (got - want).abs() < tolerance,
                            "{z}s M[{a}][{b}] {got} vs {want}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_maps_rise_is_m_transposed_g_in_the_world() {
        let s = 0.02;
        let k = CubicSpline::new(2.0 * s);
        let plane = |inward: Vec3| {
            let pose = crate::solid::Pose {
                position_m: Vec3::ZERO,
                orientation: glam::Quat::from_rotation_arc(Vec3::Z, inward),
            };
            Solid::new("plane", Shape::Plane, pose, crate::solid::Motion::Static)
        };
        let g = Vec3::new(0.0, 0.0, -9.81);
        let (n, t) = PlaneProfile::new(&k, wall_offset(&k, s)).moment_at(0.5 * s);
        // A floor pushes up with the normal moment, a wall (inward +x) with the
        // tangential one, both along g: the liquid under and beside the particle is
        // deeper.
        for (inward, at, want) in [
            (Vec3::Z, Vec3::new(0.1, 0.2, 0.5 * s), g * n),
            (Vec3::X, Vec3::new(0.5 * s, 0.2, 0.1), g * t),
        ] {
            let solid = plane(inward);
            let states = [solid.state_at(0.0)];
            let maps = DensityMaps::new(std::slice::from_ref(&solid), &states, &k, s, g);
            let rise = maps.sample(at).pressure_rise;
            assert!((rise - want).length() < 1e-4, "{rise:?} vs {want:?}");
        }
    }

    #[test]
    #[ignore = "prints the profile and a cube map for a look"]
    fn probe_numbers() {
        let s = 0.02;
        let k = CubicSpline::new(2.0 * s);
        let d = wall_offset(&k, s);
        let p = PlaneProfile::new(&k, d);
        eprintln!(
            "offset {d}  P(-s/2) {:?} P(0) {:?} P(s/4) {:?} P(s/2) {:?} P(s) {:?}",
            p.at(-0.5 * s),
            p.at(0.0),
            p.at(0.25 * s),
            p.at(0.5 * s),
            p.at(s)
        );
        let (shape, g) = cube_map(&k, d);
        let c = Vec3::new(0.0, -0.2, 0.03);
        for (a, b) in [(0.0, 0.0), (0.5, 0.5), (0.5, 1.5), (1.5, 0.5), (0.25, 0.25)] {
            let x = c + Vec3::new(0.0, a * s, b * s);
            eprintln!(
                "corner +{a}s,+{b}s: {:?} sdf {}",
                g.at(x),
                shape.material_sdf(x)
            );
        }
        for z in [0.0, 0.25, 0.5, 1.0] {
            let x = Vec3::new(0.0, 0.0, 0.03 + z * s);
            eprintln!("grid at {z}s above floor: {:?}", g.at(x));
        }
    }
}
