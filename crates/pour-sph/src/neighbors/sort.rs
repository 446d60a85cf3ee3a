//! The grid's counting sort of points by cell, stable and in parallel.
//!
//! The cells are cut into as many consecutive ranges as there are threads (fewer for
//! few points); each task reads all the points' cells in order and counts, then places,
//! only those of its own range, into its own part of the output. Each point's slot is
//! therefore the one of the sequential stable sort, whatever the number of threads.

use crate::math::Vec3;
use glam::Vec3A;
use rayon::prelude::*;

/// Points per task below which one task does it all.
const MIN_POINTS_PER_TASK: usize = 16_384;

/// Scratch kept across sorts, so that rebuilding does not allocate.
#[derive(Clone, Debug, Default)]
pub(super) struct SortScratch {
    /// Insertion cursor per cell.
    cursor: Vec<u32>,
    /// Points of each range of cells.
    range_totals: Vec<u32>,
}

/// The output of [`counting_sort`].
pub(super) struct Sorted<'a> {
    /// `cell_start[c]..cell_start[c + 1]` are the slots of cell `c` (resized to cells + 1).
    pub cell_start: &'a mut Vec<u32>,
    /// The point index of each slot.
    pub index: &'a mut [u32],
    /// The point of each slot, in a 16-byte SSE vector.
    pub position: &'a mut [Vec3A],
}

/// Sorts the points (`cell_of[i]` is the cell of `points[i]`, all `< n_cells`) by cell,
/// stably.
pub(super) fn counting_sort(
    cell_of: &[u32],
    points: &[Vec3],
    n_cells: usize,
    scratch: &mut SortScratch,
    out: Sorted<'_>,
) {
    let n = cell_of.len();
    let tasks = rayon::current_num_threads()
        .min(n / MIN_POINTS_PER_TASK)
        .max(1);
    let range = n_cells.div_ceil(tasks).max(1);
    let cell_start = out.cell_start;
    cell_start.clear();
    cell_start.resize(n_cells + 1, 0);

    // Counts per cell, then their running sum within each range of cells.
    let counts = &mut cell_start[1..];
    counts
        .par_chunks_mut(range)
        .enumerate()
        .map(|(k, counts)| {
            let first = k * range;
            for &c in cell_of {
                if let Some(count) = counts.get_mut((c as usize).wrapping_sub(first)) {
                    *count += 1;
                }
            }
            let mut sum = 0;
            for count in counts.iter_mut() {
                sum += *count;
                *count = sum;
            }
            sum
        })
        .collect_into_vec(&mut scratch.range_totals);
    // Offsets of the ranges, then the global running sum.
    let mut base = 0;
    for t in scratch.range_totals.iter_mut() {
        let total = *t;
        *t = base;
        base += total;
    }
    counts
        .par_chunks_mut(range)
        .zip(scratch.range_totals.par_iter())
        .for_each(|(ends, &base)| ends.iter_mut().for_each(|e| *e += base));

    scratch.cursor.clear();
    scratch.cursor.extend_from_slice(&cell_start[..n_cells]);
    let parts = Parts {
        cell_of,
        points,
        cell_start,
        range,
    };
    parts.place(
        0,
        n_cells.div_ceil(range),
        &mut scratch.cursor,
        out.index,
        out.position,
    );
}

struct Parts<'a> {
    cell_of: &'a [u32],
    points: &'a [Vec3],
    cell_start: &'a [u32],
    range: usize,
}

impl Parts<'_> {
    /// Places the points of cell ranges `k0..k1` into `index` and `position`, which are
    /// their slots; `cursor` holds the next slot of each of their cells.
    fn place(
        &self,
        k0: usize,
        k1: usize,
        cursor: &mut [u32],
        index: &mut [u32],
        pos: &mut [Vec3A],
    ) {
        let first_cell = k0 * self.range;
        if k1 - k0 > 1 {
            let mid = (k0 + k1) / 2;
            let split_cell = mid * self.range;
            let split_slot = (self.cell_start[split_cell] - self.cell_start[first_cell]) as usize;
            let (cursor_a, cursor_b) = cursor.split_at_mut(split_cell - first_cell);
            let (index_a, index_b) = index.split_at_mut(split_slot);
            let (pos_a, pos_b) = pos.split_at_mut(split_slot);
            rayon::join(
                || self.place(k0, mid, cursor_a, index_a, pos_a),
                || self.place(mid, k1, cursor_b, index_b, pos_b),
            );
            return;
        }
        let base = self.cell_start[first_cell];
        for (i, (&c, &p)) in self.cell_of.iter().zip(self.points).enumerate() {
            if let Some(slot) = cursor.get_mut((c as usize).wrapping_sub(first_cell)) {
                let s = (*slot - base) as usize;
                index[s] = i as u32;
                pos[s] = Vec3A::from(p);
                *slot += 1;
            }
        }
    }
}
