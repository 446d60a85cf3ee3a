//! The exact uniform grid: cells of edge ≥ the search radius, particles counting-sorted by
//! cell into flat arrays, and a query that visits the 27 cells around a point.
//!
//! Cells are numbered x-fastest, so the three cells of one x-row are contiguous in the
//! sorted arrays: a query visits 9 contiguous ranges. Positions are copied in sorted order
//! so that the inner loop streams memory. The arrays are kept across rebuilds and only
//! grow, so a running simulation does not allocate here.

use crate::math::{Aabb, Real, Vec3};
use rayon::prelude::*;

/// Cells beyond this many are refused: the particles have spread over a region far too
/// large for a dense grid (a sign of a diverged state, or of a missing domain).
pub const MAX_CELLS: usize = 1 << 27;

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
    /// The point of each sorted slot.
    sorted_position: Vec<Vec3>,
    /// Insertion cursor per cell, kept to avoid allocating on rebuild.
    cursor: Vec<u32>,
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
        self.sorted_position.resize(points.len(), Vec3::ZERO);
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
        self.cell_start.clear();
        self.cell_start.resize(n_cells + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.cell_start[..n_cells]);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.cursor[c as usize];
            self.sorted_index[*slot as usize] = i as u32;
            *slot += 1;
        }
        let sorted_index = &self.sorted_index;
        self.sorted_position
            .par_iter_mut()
            .zip(sorted_index.par_iter())
            .with_min_len(4096)
            .for_each(|(x, &i)| *x = points[i as usize]);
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
        let c = ((p - self.origin) * self.inv_cell).floor();
        let (cx, cy, cz) = (c.x as i32, c.y as i32, c.z as i32);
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
                for s in start..end {
                    f(self.sorted_index[s] as usize, self.sorted_position[s]);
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
        let c = ((p - self.origin) * self.inv_cell).floor();
        let [nx, ny, nz] = self.dims;
        let (cx, cy, cz) = (c.x as i32, c.y as i32, c.z as i32);
        if cx < 0 || cy < 0 || cz < 0 || cx >= nx || cy >= ny || cz >= nz {
            return;
        }
        let cell = linear_cell([cx, cy, cz], self.dims) as usize;
        for s in self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize {
            f(self.sorted_index[s] as usize, self.sorted_position[s]);
        }
    }

    /// Calls `f(j, x_j − p, |x_j − p|²)` for every point `j` with `|x_j − p| < radius`,
    /// `radius ≤ cell_size`.
    #[inline]
    pub fn for_each_within(&self, p: Vec3, radius: Real, mut f: impl FnMut(usize, Vec3, Real)) {
        let r2 = radius * radius;
        self.for_each_candidate(p, |j, xj| {
            let d = xj - p;
            let q2 = d.length_squared();
            if q2 < r2 {
                f(j, d, q2);
            }
        });
    }
}

/// Integer cell coordinates of `p`, clamped into the grid.
#[inline]
fn cell_coords(p: Vec3, origin: Vec3, inv: Real, dims: [i32; 3]) -> [i32; 3] {
    let c = ((p - origin) * inv).floor();
    [
        (c.x as i32).clamp(0, dims[0] - 1),
        (c.y as i32).clamp(0, dims[1] - 1),
        (c.z as i32).clamp(0, dims[2] - 1),
    ]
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
