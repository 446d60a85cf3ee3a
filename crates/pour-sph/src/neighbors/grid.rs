//! The uniform grid: particles counting-sorted by cell (in parallel, see `sort.rs`) into
//! flat arrays, and queries that visit the 27 cells around a point or the rows of cells
//! within a radius of it.
//!
//! Cells are numbered x-fastest, so the three cells of one x-row are contiguous in the
//! sorted arrays: a query visits 9 contiguous ranges. Positions are copied in sorted order
//! so that the inner loop streams memory. The arrays are kept across rebuilds and only
//! grow, so a running simulation does not allocate here.

use super::sort::{SortScratch, Sorted, counting_sort};
use crate::math::{Aabb, Real, Vec3};
use glam::Vec3A;
use rayon::prelude::*;

/// Cells beyond this many are refused: the particles have spread over a region far too
/// large for a dense grid (a sign of a diverged state, or of a missing domain).
pub const MAX_CELLS: usize = 1 << 27;

/// Rows in y of a query whose gaps [`UniformGrid::for_each_row_within`] computes once
/// (a support radius over cells of h/2 spans 5 or 6).
const MAX_ROW_SPAN: usize = 8;

/// A uniform grid over a set of points.
#[derive(Clone, Debug, Default)]
pub struct UniformGrid {
    cell_size: Real,
    inv_cell: Real,
    origin: Vec3,
    dims: [i32; 3],
    /// Cell index of each point, in the caller's order.
    cell_of: Vec<u32>,
    /// `cell_start[c]..cell_start[c + 1]` are the sorted slots of cell `c`.
    cell_start: Vec<u32>,
    /// The caller's index of each sorted slot.
    sorted_index: Vec<u32>,
    /// The point of each sorted slot, in a 16-byte SSE vector: a candidate's distance
    /// test is one load, one subtraction and one product.
    sorted_position: Vec<Vec3A>,
    /// Scratch of the sort, kept to avoid allocating on rebuild.
    scratch: SortScratch,
}

impl UniformGrid {
    /// An empty grid of cell edge `cell_size` (m).
    pub fn new(cell_size: Real) -> Self {
        Self {
            cell_size,
            inv_cell: 1.0 / cell_size,
            ..Default::default()
        }
    }

    /// Cell edge (m).
    pub fn cell_size(&self) -> Real {
        self.cell_size
    }

    /// The caller's index of each sorted slot: the points in cell order (cells x-fastest,
    /// then y, then z; within a cell in the caller's order). Empty before the first
    /// rebuild. Permuting the per-particle arrays into this order (`new[s] =
    /// old[order[s]]`) puts neighbours near each other in memory.
    pub fn sorted_indices(&self) -> &[u32] {
        &self.sorted_index
    }

    /// The caller's indices in Z-order (Morton 1966): cells of edge `group` grid cells
    /// ordered by the interleaved bits of their integer coordinates, the points of one
    /// such cell in the grid's cell order. Unlike [`Self::sorted_indices`] (x-rows, then
    /// planes), points close in space in any direction are mostly close in this order.
    /// `keys` is scratch, `out` receives the order; both are reused, so this does not
    /// allocate once they are large enough. Depends only on the positions.
    pub fn morton_order(&self, group: i32, keys: &mut Vec<(u64, u32)>, out: &mut Vec<u32>) {
        out.clear();
        keys.clear();
        let n_cells = self.cell_count();
        if n_cells == 0 {
            return;
        }
        let g = group.max(1);
        // Every slot with the key of its Morton cell; the slot breaks ties, so the
        // (unstable, parallel) sort gives one order for any thread count.
        let (dims, starts) = (self.dims, &self.cell_start);
        keys.resize(self.sorted_index.len(), (0, 0));
        keys.par_chunks_mut(4096)
            .enumerate()
            .for_each(|(chunk, out_keys)| {
                let first = chunk * 4096;
                // The cell of the chunk's first slot, then walk forward.
                let mut c = starts.partition_point(|&s| s as usize <= first) - 1;
                for (k, key) in out_keys.iter_mut().enumerate() {
                    let slot = first + k;
                    while starts[c + 1] as usize <= slot {
                        c += 1;
                    }
                    let cell = c as i32;
                    let (x, y, z) = (
                        cell % dims[0],
                        (cell / dims[0]) % dims[1],
                        cell / (dims[0] * dims[1]),
                    );
                    let code = morton3(x / g, y / g, z / g);
                    *key = (code, slot as u32);
                }
            });
        keys.par_sort_unstable();
        out.resize(keys.len(), 0);
        out.par_iter_mut()
            .zip(keys.par_iter())
            .with_min_len(4096)
            .for_each(|(o, &(_, slot))| *o = self.sorted_index[slot as usize]);
    }

    /// Number of cells of the current grid.
    pub fn cell_count(&self) -> usize {
        self.cell_start.len().saturating_sub(1)
    }

    /// Rebuilds the grid over `points`. Returns `false` (and leaves an empty grid) when
    /// the points would need more than [`MAX_CELLS`] cells or are not finite.
    pub fn rebuild(&mut self, points: &[Vec3]) -> bool {
        let bounds = parallel_bounds(points);
        self.cell_of.resize(points.len(), 0);
        self.sorted_index.resize(points.len(), 0);
        self.sorted_position.resize(points.len(), Vec3A::ZERO);
        if points.is_empty() {
            self.dims = [0; 3];
            self.cell_start.clear();
            self.cell_start.push(0);
            return true;
        }
        if !(bounds.min.is_finite() && bounds.max.is_finite()) {
            return self.clear_failed();
        }
        let cells = (bounds.size() * self.inv_cell).floor() + Vec3::splat(2.0);
        if cells.x * cells.y * cells.z > MAX_CELLS as f32 {
            return self.clear_failed();
        }
        // Cells sit on a lattice fixed in the world, so that which points share a cell
        // does not depend on where the others are (the paper's voxels, §3.1).
        self.origin = (bounds.min * self.inv_cell).floor() * self.cell_size;
        let cells = ((bounds.max - self.origin) * self.inv_cell).floor() + Vec3::ONE;
        self.dims = [cells.x as i32, cells.y as i32, cells.z as i32];
        let n_cells = (self.dims[0] * self.dims[1] * self.dims[2]) as usize;

        let (origin, inv, dims) = (self.origin, self.inv_cell, self.dims);
        self.cell_of
            .par_iter_mut()
            .zip(points.par_iter())
            .with_min_len(4096)
            .for_each(|(c, &p)| *c = linear_cell(cell_coords(p, origin, inv, dims), dims));

        // Counting sort, stable: slots of a cell are in the caller's order.
        counting_sort(
            &self.cell_of,
            points,
            n_cells,
            &mut self.scratch,
            Sorted {
                cell_start: &mut self.cell_start,
                index: &mut self.sorted_index,
                position: &mut self.sorted_position,
            },
        );
        true
    }

    fn clear_failed(&mut self) -> bool {
        self.dims = [0; 3];
        self.cell_start.clear();
        self.cell_start.push(0);
        false
    }

    /// Calls `f(j, x_j)` for every point `j` in the 27 cells around `p`: every point
    /// within one cell edge of `p`, and some farther ones (callers test the distance).
    #[inline]
    pub fn for_each_candidate(&self, p: Vec3, mut f: impl FnMut(usize, Vec3)) {
        if self.dims[0] == 0 {
            return;
        }
        let [cx, cy, cz] = floor_i32((p - self.origin) * self.inv_cell);
        let [nx, ny, nz] = self.dims;
        if cx < -1 || cy < -1 || cz < -1 || cx > nx || cy > ny || cz > nz {
            return;
        }
        let x0 = (cx - 1).max(0);
        let x1 = (cx + 1).min(nx - 1);
        if x0 > x1 {
            return;
        }
        for z in (cz - 1).max(0)..=(cz + 1).min(nz - 1) {
            for y in (cy - 1).max(0)..=(cy + 1).min(ny - 1) {
                let row = (y + ny * z) * nx;
                let start = self.cell_start[(row + x0) as usize] as usize;
                let end = self.cell_start[(row + x1 + 1) as usize] as usize;
                let (index, position) = (
                    &self.sorted_index[start..end],
                    &self.sorted_position[start..end],
                );
                for (&j, &x_j) in index.iter().zip(position) {
                    f(j as usize, x_j.into());
                }
            }
        }
    }

    /// Calls `f(j, x_j)` for every point `j` in the cell that holds `p`.
    #[inline]
    pub fn for_each_in_cell(&self, p: Vec3, mut f: impl FnMut(usize, Vec3)) {
        if self.dims[0] == 0 {
            return;
        }
        let [cx, cy, cz] = floor_i32((p - self.origin) * self.inv_cell);
        let [nx, ny, nz] = self.dims;
        if cx < 0 || cy < 0 || cz < 0 || cx >= nx || cy >= ny || cz >= nz {
            return;
        }
        let cell = linear_cell([cx, cy, cz], self.dims) as usize;
        let (start, end) = (
            self.cell_start[cell] as usize,
            self.cell_start[cell + 1] as usize,
        );
        let (index, position) = (
            &self.sorted_index[start..end],
            &self.sorted_position[start..end],
        );
        for (&j, &x_j) in index.iter().zip(position) {
            f(j as usize, x_j.into());
        }
    }

    /// Calls `f(j, x_j − p, |x_j − p|²)` for every point `j` with `|x_j − p| < radius`,
    /// in the order of [`Self::for_each_row_within`].
    #[inline]
    pub fn for_each_within(&self, p: Vec3, radius: Real, mut f: impl FnMut(usize, Vec3, Real)) {
        let r2 = radius * radius;
        let p_a = Vec3A::from(p);
        self.for_each_row_within(p, radius, |index, position| {
            for (&j, &x_j) in index.iter().zip(position) {
                let d = x_j - p_a;
                let q2 = d.length_squared();
                if q2 < r2 {
                    f(j as usize, d.into(), q2);
                }
            }
        });
    }

    /// Calls `f(indices, points)` for each x-row of cells (z outer, y inner, rows in
    /// memory order) that may hold points within `radius` of `p`: the row's cells that
    /// overlap `[p.x − radius, p.x + radius]`, and only rows whose y-z cross-section comes
    /// closer to `p` than `radius`. The two slices are parallel: the callers' indices and
    /// the points of a contiguous run of sorted slots. Every point within `radius` is in
    /// one of them; callers test the distance.
    #[inline]
    pub fn for_each_row_within(&self, p: Vec3, radius: Real, mut f: impl FnMut(&[u32], &[Vec3A])) {
        if self.dims[0] == 0 {
            return;
        }
        let [nx, ny, nz] = self.dims;
        let local = (p - self.origin) * self.inv_cell;
        // A hair wider than the radius, so that rounding in the cell coordinates never
        // drops a row or a cell that holds a point just inside it.
        let reach = radius * self.inv_cell * (1.0 + 1e-5);
        let lo = floor_i32(local - Vec3::splat(reach));
        let hi = floor_i32(local + Vec3::splat(reach));
        let (x0, x1) = (lo[0].max(0), hi[0].min(nx - 1));
        let (y0, y1) = (lo[1].max(0), hi[1].min(ny - 1));
        let (z0, z1) = (lo[2].max(0), hi[2].min(nz - 1));
        if x0 > x1 {
            return;
        }
        let reach2 = reach * reach;
        // Squared distance (in cells) from `t` to the cell interval [c, c + 1].
        let gap2 = |t: Real, c: i32| {
            let d = (c as Real - t).max(t - (c + 1) as Real).max(0.0);
            d * d
        };
        // The y gaps once per query, not once per (z, y) row: they do not depend on z.
        // A query spans at most `MAX_ROW_SPAN` rows in y unless the radius is many cells
        // wide; then the gaps are computed per row as they come.
        let mut gaps_y = [0.0; MAX_ROW_SPAN];
        let span_y = (y1 - y0 + 1) as usize;
        let cached = span_y <= MAX_ROW_SPAN;
        if cached {
            for (k, g) in gaps_y[..span_y].iter_mut().enumerate() {
                *g = gap2(local.y, y0 + k as i32);
            }
        }
        for z in z0..=z1 {
            let dz2 = gap2(local.z, z);
            for y in y0..=y1 {
                let dy2 = if cached {
                    gaps_y[(y - y0) as usize]
                } else {
                    gap2(local.y, y)
                };
                if dz2 + dy2 >= reach2 {
                    continue;
                }
                let row = ((y + ny * z) * nx) as usize;
                let start = self.cell_start[row + x0 as usize] as usize;
                let end = self.cell_start[row + x1 as usize + 1] as usize;
                f(
                    &self.sorted_index[start..end],
                    &self.sorted_position[start..end],
                );
            }
        }
    }
}

/// Integer cell coordinates of `p`, clamped into the grid.
#[inline]
fn cell_coords(p: Vec3, origin: Vec3, inv: Real, dims: [i32; 3]) -> [i32; 3] {
    let [x, y, z] = floor_i32((p - origin) * inv);
    [
        x.clamp(0, dims[0] - 1),
        y.clamp(0, dims[1] - 1),
        z.clamp(0, dims[2] - 1),
    ]
}

/// `v.floor()` as integers, saturating (NaN gives 0). Without SSE4.1 (the default
/// x86-64 target) `f32::floor` is a library call; this is a few instructions inline.
#[inline]
fn floor_i32(v: Vec3) -> [i32; 3] {
    let f = |x: Real| {
        let t = x as i32;
        t.saturating_sub((x < t as Real) as i32)
    };
    [f(v.x), f(v.y), f(v.z)]
}

/// The Morton code of non-negative cell coordinates (21 bits each): x in bit 0, y in
/// bit 1, z in bit 2, then the next bits of each.
#[inline]
fn morton3(x: i32, y: i32, z: i32) -> u64 {
    fn spread(v: i32) -> u64 {
        let mut v = (v.max(0) as u64) & 0x1f_ffff;
        v = (v | (v << 32)) & 0x1f_0000_0000_ffff;
        v = (v | (v << 16)) & 0x1f_0000_ff00_00ff;
        v = (v | (v << 8)) & 0x100f_00f0_0f00_f00f;
        v = (v | (v << 4)) & 0x10c3_0c30_c30c_30c3;
        v = (v | (v << 2)) & 0x1249_2492_4924_9249;
        v
    }
    spread(x) | (spread(y) << 1) | (spread(z) << 2)
}

#[inline]
fn linear_cell(c: [i32; 3], dims: [i32; 3]) -> u32 {
    (c[0] + dims[0] * (c[1] + dims[1] * c[2])) as u32
}

/// The bounding box of `points`, reduced in parallel (min and max are exact, so the
/// result does not depend on the number of threads).
pub fn parallel_bounds(points: &[Vec3]) -> Aabb {
    points
        .par_iter()
        .with_min_len(8192)
        .fold(|| Aabb::EMPTY, |b, &p| b.grow(p))
        .reduce(|| Aabb::EMPTY, Aabb::union)
}

#[cfg(test)]
mod morton_tests {
    use super::*;

    #[test]
    fn morton_codes_interleave_the_bits() {
        assert_eq!(morton3(0, 0, 0), 0);
        assert_eq!(morton3(1, 0, 0), 1);
        assert_eq!(morton3(0, 1, 0), 2);
        assert_eq!(morton3(0, 0, 1), 4);
        assert_eq!(morton3(2, 0, 0), 8);
        assert_eq!(morton3(3, 3, 3), 63);
        let big = (1 << 21) - 1;
        assert_eq!(morton3(big, big, big), (1u64 << 63) - 1);
    }

    #[test]
    fn the_morton_order_is_a_permutation_that_groups_cells() {
        // A 16³ lattice one grid cell apart, shuffled by a fixed stride.
        let mut points = Vec::new();
        for k in 0..16 {
            for j in 0..16 {
                for i in 0..16 {
                    points.push(Vec3::new(i as Real, j as Real, k as Real) + Vec3::splat(0.5));
                }
            }
        }
        let n = points.len();
        let shuffled: Vec<Vec3> = (0..n).map(|i| points[(i * 1237) % n]).collect();
        let mut grid = UniformGrid::new(1.0);
        assert!(grid.rebuild(&shuffled));
        let (mut keys, mut order) = (Vec::new(), Vec::new());
        grid.morton_order(1, &mut keys, &mut order);
        let mut seen = vec![false; n];
        for &i in &order {
            assert!(!seen[i as usize]);
            seen[i as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
        // The first 8 in Z-order are the 2×2×2 corner block.
        for &i in &order[..8] {
            let p = shuffled[i as usize];
            assert!(p.max_element() < 2.0, "{p:?}");
        }
        // Consecutive points are close: the mean step is far below the x-row order's.
        let mean_step = |ord: &[u32]| {
            ord.windows(2)
                .map(|w| (shuffled[w[0] as usize] - shuffled[w[1] as usize]).length())
                .sum::<Real>()
                / (n - 1) as Real
        };
        assert!(mean_step(&order) < 2.0, "{}", mean_step(&order));
    }
}
