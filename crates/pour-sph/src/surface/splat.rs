//! Splatting particles' kernels onto the grid points of one block.
//!
//! A particle adds `V W(x − x_j)` to every point closer than `h`. Along x those points lie
//! among a fixed run of `LANES = 2 ⌈h / c⌉` (rounded up to a power of two) consecutive
//! points starting at `⌊x_j / c⌋ − ⌈h / c⌉ + 1`; the kernel is exactly 0 at the others. A
//! run of constant length needs no square root to find its ends and is an inner loop the
//! compiler turns into vector code. Runs may stick out of the block along x, so they land
//! in a buffer padded along x, and the block's own points are copied out of it at the end.

use super::field::{BLOCK_CELLS, BLOCK_POINTS, ceil_i32, floor_i32, poly6_shape};
use crate::math::Vec3;

/// Most rows of a block (along y) a particle's kernel reaches: `BLOCK_POINTS`.
const MAX_ROWS: usize = BLOCK_POINTS;

/// Per-thread buffer of [`super::field::BinnedParticles::sample_block`], sized once for a
/// cell and support radius and reused for every block.
pub struct SampleScratch {
    /// `⌈h / c⌉`: cells from a particle to the farthest point its kernel reaches.
    reach_cells: i32,
    /// The block's points with [`Self::pad_lo`] extra points before each row along x and
    /// enough after it for a run that starts at the row's last point.
    padded: Vec<f32>,
}

impl SampleScratch {
    /// The longest run: `h / c` is at most 64 ([`crate::surface::SurfaceParams::validate`]).
    pub(super) const MAX_LANES: usize = 128;

    /// The buffer for cells of `cell_m` and kernel support `support_m` (m).
    pub fn new(cell_m: f32, support_m: f32) -> Self {
        let reach_cells = ceil_i32(support_m / cell_m).max(1);
        let mut scratch = Self {
            reach_cells,
            padded: Vec::new(),
        };
        scratch.padded = vec![0.0; scratch.row_len() * BLOCK_POINTS * BLOCK_POINTS];
        scratch
    }

    /// Points per run: `2 ⌈h / c⌉` rounded up to a power of two, at least 8 (two SSE or
    /// one AVX register).
    pub(super) fn lanes(&self) -> usize {
        (2 * self.reach_cells as usize)
            .next_power_of_two()
            .clamp(8, Self::MAX_LANES)
    }

    /// Padding before a row: a run starts at most `2 ⌈h / c⌉ − 1` points before the block
    /// (its particle lies less than `h` before the block's first point), one more for
    /// rounding.
    fn pad_lo(&self) -> usize {
        2 * self.reach_cells as usize
    }

    /// Length of a padded row: a run ends at most `lanes − 1` points after the block, one
    /// more for rounding.
    fn row_len(&self) -> usize {
        self.pad_lo() + BLOCK_POINTS + self.lanes()
    }
}

/// One block being sampled, with runs of `LANES` points.
pub(super) struct BlockSplat<'a, const LANES: usize> {
    /// Lowest grid index of the block per axis.
    pub base: [i32; 3],
    /// Highest grid index of the block per axis (`base + BLOCK_CELLS`).
    pub top: [i32; 3],
    padded: &'a mut [f32],
    pad_lo: usize,
    row_len: usize,
    reach_cells: i32,
    cell_m: f32,
    inv_cell: f32,
    h2: f32,
    inv_h2: f32,
}

impl<'a, const LANES: usize> BlockSplat<'a, LANES> {
    /// Starts block `block` (block coordinates) for cells of `cell_m` and support `h` (m),
    /// clearing the buffer of `scratch`.
    pub fn new(scratch: &'a mut SampleScratch, block: [i32; 3], cell_m: f32, h: f32) -> Self {
        debug_assert_eq!(scratch.lanes(), LANES);
        let (pad_lo, row_len, reach_cells) =
            (scratch.pad_lo(), scratch.row_len(), scratch.reach_cells);
        let padded = scratch.padded.as_mut_slice();
        padded.fill(0.0);
        let base = block.map(|v| v * BLOCK_CELLS);
        Self {
            base,
            top: base.map(|v| v + BLOCK_CELLS),
            padded,
            pad_lo,
            row_len,
            reach_cells,
            cell_m,
            inv_cell: 1.0 / cell_m,
            h2: h * h,
            inv_h2: 1.0 / (h * h),
        }
    }

    /// Adds `vol · W(x − p)` to the points `x` of the block closer than `h` to `p`, whose
    /// y and z grid indices lie in `lo..=hi` (before clipping to the block).
    #[inline(always)]
    pub fn add(&mut self, p: Vec3, vol: f32, lo: [i32; 2], hi: [i32; 2]) {
        let (c, h2, inv_h2) = (self.cell_m, self.h2, self.inv_h2);
        let (base, top) = (self.base, self.top);
        let (jlo, jhi) = (lo[0].max(base[1]), hi[0].min(top[1]));
        let (klo, khi) = (lo[1].max(base[2]), hi[1].min(top[2]));
        let i_first = floor_i32(p.x * self.inv_cell) - self.reach_cells + 1;
        let mut dx2_lanes = [0.0f32; LANES];
        for (l, d2) in dx2_lanes.iter_mut().enumerate() {
            let dx = (i_first + l as i32) as f32 * c - p.x;
            *d2 = dx * dx;
        }
        let run_start = (i_first - base[0] + self.pad_lo as i32) as usize;
        // dy² of the rows, at most 2 ⌈h / c⌉ + 1 of them (one more for rounding).
        let mut dy2_rows = [0.0f32; MAX_ROWS];
        let rows = (jhi - jlo + 1).clamp(0, MAX_ROWS as i32) as usize;
        for (r, d2) in dy2_rows[..rows].iter_mut().enumerate() {
            let dy = (jlo + r as i32) as f32 * c - p.y;
            *d2 = dy * dy;
        }
        for k in klo..=khi {
            let dz = k as f32 * c - p.z;
            let dz2 = dz * dz;
            let mut row = ((k - base[2]) as usize * BLOCK_POINTS + (jlo - base[1]) as usize)
                * self.row_len
                + run_start;
            for &dy2 in &dy2_rows[..rows] {
                let r2 = dy2 + dz2;
                if r2 < h2
                    && let Some(run) = self.padded[row..].first_chunk_mut::<LANES>()
                {
                    for l in 0..LANES {
                        run[l] += vol * poly6_shape(dx2_lanes[l] + r2, inv_h2);
                    }
                }
                row += self.row_len;
            }
        }
    }

    /// Copies the block's `(BLOCK_CELLS + 1)³` points to `out` (x fastest, then y, then z).
    pub fn copy_points_to(&self, out: &mut [f32]) {
        let np = BLOCK_POINTS;
        for (dst, src) in out
            .chunks_exact_mut(np)
            .zip(self.padded.chunks_exact(self.row_len))
        {
            dst.copy_from_slice(&src[self.pad_lo..self.pad_lo + np]);
        }
    }
}
