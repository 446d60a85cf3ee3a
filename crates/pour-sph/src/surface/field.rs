//! The sparse grid and the scalar field sampled on it.
//!
//! Grid points sit at integer multiples of the cell size `c` (the world origin is a grid
//! point), so the grid does not depend on the particles' bounding box. The grid is cut
//! into blocks of [`BLOCK_CELLS`]³ cells; a block exists only if some particle's kernel
//! support reaches one of its points, so memory grows with the liquid, never with the
//! box around it. Each block is sampled on its own `(BLOCK_CELLS + 1)³` points; points on
//! a face shared by two blocks get bit-identical values in both, because each value is a
//! sum over the same particles in the same (global, sorted) order.
//!
//! The field is the SPH colour field of Müller, Charypar & Gross 2003 (§4.4),
//! `c(x) = Σ_j V_j W(x − x_j, h)` with particle volumes `V_j = 1 / Σ_k W(x_j − x_k, h)`
//! (the particles' own number density, so the field is 1 in the bulk whatever the
//! spacing, and an isolated particle still reaches 1 at its centre) and the poly6 kernel
//! `W ∝ (1 − q²/h²)³` (Müller 2003 eq. 20; its normalisation cancels).

use super::splat::{BlockSplat, SampleScratch};
use crate::math::Vec3;
use rayon::prelude::*;

/// Cells along each edge of a block.
pub const BLOCK_CELLS: i32 = 16;
/// Grid points along each edge of a block.
pub const BLOCK_POINTS: usize = BLOCK_CELLS as usize + 1;
/// Grid points in a block.
pub const BLOCK_LEN: usize = BLOCK_POINTS * BLOCK_POINTS * BLOCK_POINTS;

/// Particles whose volumes are computed together, one per lane.
const VOLUME_GROUP: usize = 8;

/// Block coordinates are stored biased by this in 17 bits each.
const BLOCK_BIAS: i32 = 1 << 16;
/// Largest particle coordinate, in cells, that the packed keys can hold.
pub const MAX_CELL_COORD: f32 = ((BLOCK_BIAS - 2) * BLOCK_CELLS) as f32;

/// Packs block coordinates into a key whose order is z-major (z, then y, then x).
pub fn block_key(b: [i32; 3]) -> u64 {
    let f = |v: i32| (v + BLOCK_BIAS) as u64;
    (f(b[2]) << 34) | (f(b[1]) << 17) | f(b[0])
}

/// Inverse of [`block_key`].
pub fn block_coords(key: u64) -> [i32; 3] {
    let f = |v: u64| (v & 0x1_FFFF) as i32 - BLOCK_BIAS;
    [f(key), f(key >> 17), f(key >> 34)]
}

/// The poly6 kernel's shape `(1 − q²/h²)³`, zero outside the support.
#[inline(always)]
pub(super) fn poly6_shape(q2: f32, inv_h2: f32) -> f32 {
    let t = (1.0 - q2 * inv_h2).max(0.0);
    t * t * t
}

/// The particles binned by block, and by sub-cells of at least the support radius for
/// the neighbour search, with their colour-field volumes.
pub struct BinnedParticles {
    cell_m: f32,
    support_m: f32,
    /// Sub-cells per block edge (a power of two).
    subcells: i32,
    /// Positions sorted by (block, sub-cell, input index).
    positions: Vec<Vec3>,
    /// Colour-field volume of each sorted particle (dimensionless).
    volumes: Vec<f32>,
    /// Keys of the occupied blocks, ascending.
    block_keys: Vec<u64>,
    /// Particle range of block `b`: `block_starts[b]..block_starts[b + 1]`.
    block_starts: Vec<u32>,
    /// Keys `(block key << 12) | sub-cell` of the occupied sub-cells, ascending.
    sub_keys: Vec<u64>,
    /// Particle range of sub-cell `s`: `sub_starts[s]..sub_starts[s + 1]`.
    sub_starts: Vec<u32>,
    /// First sub-cell of block `b`: `block_subs[b]..block_subs[b + 1]`.
    block_subs: Vec<u32>,
}

impl BinnedParticles {
    /// Sorts `positions` into blocks of `cell_m` cells and computes their volumes for
    /// support radius `support_m`. Positions must be finite and within
    /// [`MAX_CELL_COORD`] cells of the origin.
    pub fn new(positions: &[Vec3], cell_m: f32, support_m: f32) -> Self {
        let inv_c = 1.0 / cell_m;
        let mut subcells = BLOCK_CELLS;
        while subcells > 1 && (BLOCK_CELLS / subcells) as f32 * cell_m < support_m {
            subcells /= 2;
        }
        let sub_len = BLOCK_CELLS / subcells;
        let mut keyed: Vec<(u64, u32)> = positions
            .par_iter()
            .enumerate()
            .map(|(i, &p)| {
                let q = p * inv_c;
                let q = [floor_i32(q.x), floor_i32(q.y), floor_i32(q.z)];
                let b = q.map(|v| v.div_euclid(BLOCK_CELLS));
                let s = q.map(|v| v.rem_euclid(BLOCK_CELLS) / sub_len);
                let sub = ((s[2] * subcells + s[1]) * subcells + s[0]) as u64;
                ((block_key(b) << 12) | sub, i as u32)
            })
            .collect();
        keyed.par_sort_unstable();
        let sorted: Vec<Vec3> = keyed
            .par_iter()
            .map(|&(_, i)| positions[i as usize])
            .collect();

        let mut block_keys = Vec::new();
        let mut block_starts = Vec::new();
        let mut block_subs = Vec::new();
        let mut sub_keys = Vec::new();
        let mut sub_starts = Vec::new();
        for (i, &(key, _)) in keyed.iter().enumerate() {
            if sub_keys.last() != Some(&key) {
                let bkey = key >> 12;
                if block_keys.last() != Some(&bkey) {
                    block_keys.push(bkey);
                    block_starts.push(i as u32);
                    block_subs.push(sub_keys.len() as u32);
                }
                sub_keys.push(key);
                sub_starts.push(i as u32);
            }
        }
        block_starts.push(keyed.len() as u32);
        sub_starts.push(keyed.len() as u32);
        block_subs.push(sub_keys.len() as u32);

        let mut binned = BinnedParticles {
            cell_m,
            support_m,
            subcells,
            positions: sorted,
            volumes: Vec::new(),
            block_keys,
            block_starts,
            sub_keys,
            sub_starts,
            block_subs,
        };
        binned.volumes = binned.compute_volumes();
        binned
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// `V_i = 1 / Σ_j W(x_i − x_j)`: the inverse number density from the neighbours in
    /// the 27 (or more) surrounding sub-cells, summed in sorted order.
    fn compute_volumes(&self) -> Vec<f32> {
        let h2 = self.support_m * self.support_m;
        let inv_h2 = 1.0 / h2;
        let sub_side_m = (BLOCK_CELLS / self.subcells) as f32 * self.cell_m;
        let reach = (self.support_m / sub_side_m).ceil().max(1.0) as i32;
        let per_block: Vec<Vec<f32>> = (0..self.block_keys.len())
            .into_par_iter()
            .map(|b| {
                let first = self.block_starts[b] as usize;
                let mut out = vec![0.0f32; self.block_starts[b + 1] as usize - first];
                let mut ranges = Vec::new();
                let n = self.subcells;
                let side = (n + 2 * reach) as usize;
                let mut around = vec![0..0; side * side * side];
                self.fill_sub_cells_around(b, reach, &mut around);
                for s in self.block_subs[b] as usize..self.block_subs[b + 1] as usize {
                    let sub = (self.sub_keys[s] & 0xFFF) as i32;
                    let local = [sub % n, (sub / n) % n, sub / (n * n)];
                    ranges.clear();
                    for dz in -reach..=reach {
                        for dy in -reach..=reach {
                            for dx in -reach..=reach {
                                let t = [local[0] + dx, local[1] + dy, local[2] + dz]
                                    .map(|v| (v + reach) as usize);
                                let r = &around[(t[2] * side + t[1]) * side + t[0]];
                                if !r.is_empty() {
                                    ranges.push(r.clone());
                                }
                            }
                        }
                    }
                    let members = self.sub_starts[s] as usize..self.sub_starts[s + 1] as usize;
                    for group in members.step_by(VOLUME_GROUP).map(|start| {
                        start..(start + VOLUME_GROUP).min(self.sub_starts[s + 1] as usize)
                    }) {
                        let sums = self.neighbour_sums(group.clone(), &ranges, h2, inv_h2);
                        for (i, sum) in group.zip(sums) {
                            // The particle itself always contributes 1.
                            out[i - first] = 1.0 / sum.max(1.0);
                        }
                    }
                }
                out
            })
            .collect();
        per_block.concat()
    }

    /// Fills `around` (side `n + 2 reach`, `n` sub-cells per block edge, x fastest) with
    /// the particle ranges of the sub-cells of block `b` and of those within `reach`
    /// sub-cells of it (empty where a sub-cell holds no particle), so that the neighbour
    /// sub-cells of each of `b`'s sub-cells are found without a search each.
    fn fill_sub_cells_around(&self, b: usize, reach: i32, around: &mut [std::ops::Range<usize>]) {
        let n = self.subcells;
        let side = n + 2 * reach;
        let bc = block_coords(self.block_keys[b]);
        let block_reach = (reach + n - 1) / n;
        for dz in -block_reach..=block_reach {
            for dy in -block_reach..=block_reach {
                for dx in -block_reach..=block_reach {
                    let d = [dx, dy, dz];
                    let nkey = block_key([bc[0] + dx, bc[1] + dy, bc[2] + dz]);
                    let Ok(nb) = self.block_keys.binary_search(&nkey) else {
                        continue;
                    };
                    for s in self.block_subs[nb] as usize..self.block_subs[nb + 1] as usize {
                        let sub = (self.sub_keys[s] & 0xFFF) as i32;
                        let local = [sub % n, (sub / n) % n, sub / (n * n)];
                        let t = [0, 1, 2].map(|a| d[a] * n + local[a] + reach);
                        if t.iter().all(|&v| (0..side).contains(&v)) {
                            let t = t.map(|v| v as usize);
                            let side = side as usize;
                            around[(t[2] * side + t[1]) * side + t[0]] =
                                self.sub_starts[s] as usize..self.sub_starts[s + 1] as usize;
                        }
                    }
                }
            }
        }
    }

    /// `Σ_j W(x_i − x_j)` for the particles `i` of `group` (at most [`VOLUME_GROUP`]),
    /// `j` running over `ranges` in order: one lane per particle, so each sum adds the
    /// same terms in the same order as a loop over `j` for that particle alone would
    /// (particles beyond `h` add exactly 0).
    fn neighbour_sums(
        &self,
        group: std::ops::Range<usize>,
        ranges: &[std::ops::Range<usize>],
        h2: f32,
        inv_h2: f32,
    ) -> [f32; VOLUME_GROUP] {
        let mut px = [0.0f32; VOLUME_GROUP];
        let mut py = [0.0f32; VOLUME_GROUP];
        let mut pz = [0.0f32; VOLUME_GROUP];
        // Unused lanes repeat the last particle; their sums are not read.
        let last = group.end.saturating_sub(1);
        for l in 0..VOLUME_GROUP {
            let p = self.positions[(group.start + l).min(last)];
            (px[l], py[l], pz[l]) = (p.x, p.y, p.z);
        }
        let mut sums = [0.0f32; VOLUME_GROUP];
        for r in ranges {
            for q in &self.positions[r.clone()] {
                let mut d2 = [0.0f32; VOLUME_GROUP];
                for l in 0..VOLUME_GROUP {
                    let (dx, dy, dz) = (q.x - px[l], q.y - py[l], q.z - pz[l]);
                    d2[l] = dx * dx + dy * dy + dz * dz;
                }
                for l in 0..VOLUME_GROUP {
                    // Times exactly 1 or 0: no branch, and nothing from beyond h.
                    let inside = f32::from(u8::from(d2[l] < h2));
                    sums[l] += poly6_shape(d2[l], inv_h2) * inside;
                }
            }
        }
        sums
    }

    /// Keys of every block that some particle's support reaches, ascending.
    pub fn active_blocks(&self) -> Vec<u64> {
        let inv_c = 1.0 / self.cell_m;
        let h = self.support_m;
        let mut keys: Vec<u64> = (0..self.block_keys.len())
            .into_par_iter()
            .flat_map_iter(|b| {
                let ps = &self.positions
                    [self.block_starts[b] as usize..self.block_starts[b + 1] as usize];
                let (lo, hi) = ps
                    .iter()
                    .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| {
                        (lo.min(p), hi.max(p))
                    });
                let lo = point_range_lo(lo, h, inv_c).map(|v| div_ceil(v, BLOCK_CELLS) - 1);
                let hi = point_range_hi(hi, h, inv_c).map(|v| v.div_euclid(BLOCK_CELLS));
                let mut out = Vec::new();
                for z in lo[2]..=hi[2] {
                    for y in lo[1]..=hi[1] {
                        for x in lo[0]..=hi[0] {
                            out.push(block_key([x, y, z]));
                        }
                    }
                }
                out
            })
            .collect();
        keys.par_sort_unstable();
        keys.dedup();
        keys
    }

    /// Samples the colour field on the `(BLOCK_CELLS + 1)³` points of block `key` into
    /// `out` (x fastest, then y, then z), using `scratch` (any previous contents).
    ///
    /// Each particle of the sub-cells within reach is splatted onto the block's points
    /// closer than `h` to it, in fixed-length runs along x (the `splat` module). Every
    /// point sums its particles in the global sorted order, so points on a face shared by
    /// two blocks get the same bits in both, and the values do not depend on which thread
    /// samples which block.
    pub fn sample_block(&self, key: u64, scratch: &mut SampleScratch, out: &mut [f32]) {
        match scratch.lanes() {
            8 => self.sample_block_lanes::<8>(key, scratch, out),
            16 => self.sample_block_lanes::<16>(key, scratch, out),
            32 => self.sample_block_lanes::<32>(key, scratch, out),
            64 => self.sample_block_lanes::<64>(key, scratch, out),
            _ => self.sample_block_lanes::<{ SampleScratch::MAX_LANES }>(key, scratch, out),
        }
    }

    /// [`Self::sample_block`] with runs of `LANES` points.
    fn sample_block_lanes<const LANES: usize>(
        &self,
        key: u64,
        scratch: &mut SampleScratch,
        out: &mut [f32],
    ) {
        let (c, h) = (self.cell_m, self.support_m);
        let inv_c = 1.0 / c;
        let b = block_coords(key);
        let mut splat = BlockSplat::<LANES>::new(scratch, b, c, h);
        let (base, top) = (splat.base, splat.top);
        let (base_f, top_f) = (base.map(|v| v as f32), top.map(|v| v as f32));
        let reach = (h / (BLOCK_CELLS as f32 * c)).floor() as i32 + 1;
        let n = self.subcells;
        for dz in -reach..=reach {
            for dy in -reach..=reach {
                for dx in -reach..=reach {
                    let nbc = [b[0] + dx, b[1] + dy, b[2] + dz];
                    let Ok(nb) = self.block_keys.binary_search(&block_key(nbc)) else {
                        continue;
                    };
                    let wanted = [0, 1, 2].map(|a| self.subcells_reaching(nbc[a], base[a]));
                    for s in self.block_subs[nb] as usize..self.block_subs[nb + 1] as usize {
                        let sub = (self.sub_keys[s] & 0xFFF) as i32;
                        let local = [sub % n, (sub / n) % n, sub / (n * n)];
                        if (0..3).any(|a| local[a] < wanted[a].0 || local[a] > wanted[a].1) {
                            continue;
                        }
                        let range = self.sub_starts[s] as usize..self.sub_starts[s + 1] as usize;
                        for (p, &vol) in self.positions[range.clone()]
                            .iter()
                            .zip(&self.volumes[range])
                        {
                            // Grid indices within h of p: ⌈(p − h) / c⌉ ..= ⌊(p + h) / c⌋.
                            let (lo, hi) = ((*p - h) * inv_c, (*p + h) * inv_c);
                            if lo.x > top_f[0]
                                || hi.x < base_f[0]
                                || lo.y > top_f[1]
                                || hi.y < base_f[1]
                                || lo.z > top_f[2]
                                || hi.z < base_f[2]
                            {
                                continue;
                            }
                            splat.add(
                                *p,
                                vol,
                                [ceil_i32(lo.y), ceil_i32(lo.z)],
                                [floor_i32(hi.y), floor_i32(hi.z)],
                            );
                        }
                    }
                }
            }
        }
        splat.copy_points_to(out);
    }

    /// The range of sub-cell coordinates (along one axis, within a block at block
    /// coordinate `block`) whose particles can reach the points of the block starting
    /// at cell `base`: a sub-cell spans `sub_len` cells, its particles reach `h / c`
    /// cells beyond it, and half a cell more absorbs rounding, so every particle whose
    /// kernel is non-zero at some point of the block is kept.
    fn subcells_reaching(&self, block: i32, base: i32) -> (i32, i32) {
        let n = self.subcells;
        let sub_len = BLOCK_CELLS / n;
        let reach = self.support_m / self.cell_m + 0.5;
        let top = base + BLOCK_CELLS;
        let first_cell = |s: i32| ((block * n + s) * sub_len) as f32;
        let lo = (0..n)
            .find(|&s| first_cell(s + 1) + reach >= base as f32)
            .unwrap_or(n);
        let hi = (0..n)
            .rev()
            .find(|&s| first_cell(s) - reach <= top as f32)
            .unwrap_or(-1);
        (lo, hi)
    }
}

/// `⌊x⌋` for `|x|` well inside the `i32` range, without a library call (the baseline
/// x86-64 target has no rounding instruction).
#[inline(always)]
pub(super) fn floor_i32(x: f32) -> i32 {
    let i = x as i32;
    if (i as f32) > x { i - 1 } else { i }
}

/// `⌈x⌉` for `|x|` well inside the `i32` range.
#[inline(always)]
pub(super) fn ceil_i32(x: f32) -> i32 {
    let i = x as i32;
    if (i as f32) < x { i + 1 } else { i }
}

/// Lowest grid index per axis within `h` of `p`.
#[inline]
fn point_range_lo(p: Vec3, h: f32, inv_c: f32) -> [i32; 3] {
    let v = (p - Vec3::splat(h)) * inv_c;
    [ceil_i32(v.x), ceil_i32(v.y), ceil_i32(v.z)]
}

/// Highest grid index per axis within `h` of `p`.
#[inline]
fn point_range_hi(p: Vec3, h: f32, inv_c: f32) -> [i32; 3] {
    let v = (p + Vec3::splat(h)) * inv_c;
    [floor_i32(v.x), floor_i32(v.y), floor_i32(v.z)]
}

fn div_ceil(a: i32, b: i32) -> i32 {
    -(-a).div_euclid(b)
}

/// The colour of a solid half-space seen from signed distance `d` (m, positive outside
/// the solid) with the poly6 kernel of support `h`: the fraction of the kernel's mass
/// inside the solid, `½ − (315/256) P(d/h)` with `P(u) = u − 4u³/3 + 6u⁵/5 − 4u⁷/7 + u⁹/9`
/// (the kernel integrated over planes, Müller 2003 eq. 20). 1 deep in the solid, ½ on
/// its surface, 0 beyond `h`.
pub fn solid_colour(d: f32, h: f32) -> f32 {
    if d >= h {
        return 0.0;
    }
    if d <= -h {
        return 1.0;
    }
    let u = (d / h).clamp(-1.0, 1.0);
    let u2 = u * u;
    let p = u * (1.0 + u2 * (-4.0 / 3.0 + u2 * (6.0 / 5.0 + u2 * (-4.0 / 7.0 + u2 / 9.0))));
    0.5 - 315.0 / 256.0 * p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_round_trip_and_order_z_major() {
        for b in [[0, 0, 0], [-5, 7, 3], [65000, -65000, 12]] {
            assert_eq!(block_coords(block_key(b)), b);
        }
        assert!(block_key([5, 0, 0]) < block_key([0, 1, 0]));
        assert!(block_key([0, 9, 0]) < block_key([0, 0, 1]));
    }

    #[test]
    fn solid_colour_limits() {
        assert!((solid_colour(0.0, 1.0) - 0.5).abs() < 1e-6);
        assert!(solid_colour(1.0, 1.0).abs() < 1e-6);
        assert!((solid_colour(-1.0, 1.0) - 1.0).abs() < 1e-6);
        assert!(solid_colour(0.3, 1.0) < solid_colour(0.1, 1.0));
    }

    #[test]
    fn isolated_particle_has_unit_volume_and_peak() {
        let b = BinnedParticles::new(&[Vec3::new(0.0, 0.0, 0.0)], 0.1, 0.4);
        assert_eq!(b.volumes, vec![1.0]);
        let mut out = vec![0.0; BLOCK_LEN];
        let mut scratch = SampleScratch::new(0.1, 0.4);
        b.sample_block(block_key([0, 0, 0]), &mut scratch, &mut out);
        assert!((out[0] - 1.0).abs() < 1e-6);
    }

    /// A deterministic hash of `i` in [0, 1).
    fn unit_hash(i: u64) -> f32 {
        let mut x = i.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        x ^= x >> 31;
        x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        x ^= x >> 29;
        (x >> 40) as f32 / (1u64 << 24) as f32
    }

    /// `n` particles scattered in a box of `side_m` (m) with its low corner at `low`.
    fn scattered(n: usize, low: Vec3, side_m: f32) -> Vec<Vec3> {
        (0..n as u64)
            .map(|i| {
                low + Vec3::new(unit_hash(3 * i), unit_hash(3 * i + 1), unit_hash(3 * i + 2))
                    * side_m
            })
            .collect()
    }

    /// The volumes and the sampled field equal the sums over all particles, for kernel
    /// supports of less than one cell up to sixteen cells (runs of 8 to 32 points), on a
    /// cloud spanning several blocks on both sides of the origin.
    #[test]
    fn volumes_and_field_match_brute_force_sums() {
        for (cell_m, support_m) in [(0.1f32, 0.07f32), (0.1, 0.4), (0.05, 0.275), (0.025, 0.4)] {
            let block_m = BLOCK_CELLS as f32 * cell_m;
            let points = scattered(400, Vec3::new(-1.3, -0.4, -0.7) * block_m, 2.5 * block_m);
            let binned = BinnedParticles::new(&points, cell_m, support_m);
            let h2 = support_m * support_m;
            let inv_h2 = 1.0 / h2;
            for (i, p) in binned.positions.iter().enumerate() {
                let sum: f32 = binned
                    .positions
                    .iter()
                    .map(|q| (*q - *p).length_squared())
                    .filter(|&d2| d2 < h2)
                    .map(|d2| poly6_shape(d2, inv_h2))
                    .sum();
                let v = 1.0 / sum.max(1.0);
                assert!((binned.volumes[i] - v).abs() <= 1e-6 * v, "volume {i}");
            }
            let mut scratch = SampleScratch::new(cell_m, support_m);
            let mut out = vec![0.0; BLOCK_LEN];
            let blocks = binned.active_blocks();
            assert!(blocks.len() > 8, "{} blocks", blocks.len());
            for &key in &blocks {
                binned.sample_block(key, &mut scratch, &mut out);
                let base = block_coords(key).map(|v| v * BLOCK_CELLS);
                for (idx, &value) in out.iter().enumerate() {
                    let n = BLOCK_POINTS;
                    let g = [idx % n, (idx / n) % n, idx / (n * n)];
                    let x = Vec3::new(
                        (base[0] + g[0] as i32) as f32,
                        (base[1] + g[1] as i32) as f32,
                        (base[2] + g[2] as i32) as f32,
                    ) * cell_m;
                    let direct: f32 = binned
                        .positions
                        .iter()
                        .zip(&binned.volumes)
                        .map(|(q, &vol)| vol * poly6_shape((x - *q).length_squared(), inv_h2))
                        .sum();
                    assert!(
                        (value - direct).abs() <= 1e-5,
                        "cell {cell_m}, support {support_m}, block {:?}, point {g:?}: {value} vs {direct}",
                        block_coords(key)
                    );
                }
            }
        }
    }
}
