//! Neighbour search, three ways behind one interface ([`NeighborSearch`]):
//!
//! - [`NeighborMethod::Exact`] (the default): a uniform grid of cell edge h/2
//!   ([`EXACT_CELLS_PER_RADIUS`]), the rows of cells within h of a particle and the
//!   kernel's cut-off. Equals brute force.
//! - [`NeighborMethod::PaperBlock`]: the paper's block method (§3.1): space is cut into
//!   axis-aligned voxels of edge 2h and the particles of one voxel are each other's
//!   neighbours, with no distance test. It misses neighbours across voxel faces and
//!   visits far ones that the kernel then zeroes; [`compare_with_exact`] counts both.
//! - [`NeighborMethod::BruteForce`]: all pairs, O(N²), the oracle of the tests.
//!
//! Neighbour sets include the particle itself (the SPH density sum does).
//!
//! [`NeighborList`] caches the exact neighbour sets of all particles for the passes of
//! one step.

mod grid;
mod list;
mod sort;

pub use grid::{MAX_CELLS, UniformGrid, parallel_bounds};
pub use list::{LIST_BLOCK, NeighborList};

use crate::math::{Real, Vec3};
use glam::Vec3A;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Cells per support radius of the exact grid: with cells of edge h/2 a query reads
/// 5 × 5 rows of 4–5 cells, and skips the rows whose cross-section is out of reach, so it
/// tests about half the candidates that 3 × 3 rows of cells of edge h hold; this pays
/// more than the extra rows cost (measured with `pour-bench variants`).
pub const EXACT_CELLS_PER_RADIUS: Real = 2.0;

/// Which neighbour search to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NeighborMethod {
    /// Uniform grid, exact (default).
    #[default]
    Exact,
    /// The paper's voxel blocks of edge 2h, no distance test.
    PaperBlock,
    /// All pairs; for tests.
    BruteForce,
}

impl NeighborMethod {
    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            NeighborMethod::Exact => "exact",
            NeighborMethod::PaperBlock => "paper-block",
            NeighborMethod::BruteForce => "brute-force",
        }
    }

    /// The method of [`Self::name`] `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Exact, Self::PaperBlock, Self::BruteForce]
            .into_iter()
            .find(|m| m.name() == name)
    }
}

/// A neighbour search over one set of particles for one support radius.
#[derive(Clone, Debug)]
pub struct NeighborSearch {
    method: NeighborMethod,
    support_radius: Real,
    grid: UniformGrid,
    /// Neighbour lists of the last update, when caching is on.
    cache: Option<NeighborList>,
}

impl NeighborSearch {
    /// A search of the given method for support radius `h` (m).
    pub fn new(method: NeighborMethod, support_radius: Real) -> Self {
        let cell = match method {
            NeighborMethod::PaperBlock => 2.0 * support_radius,
            _ => support_radius / EXACT_CELLS_PER_RADIUS,
        };
        Self {
            method,
            support_radius,
            grid: UniformGrid::new(cell),
            cache: None,
        }
    }

    /// This search, keeping every particle's neighbour list from each [`Self::update`]
    /// so that [`Self::for_each_neighbor_of`] reads the list instead of searching
    /// again: one search per step serves all the passes of a step (measured 24–29 %
    /// faster than two searching passes, docs/performance.md). Same neighbours, same
    /// order, so the same results bit for bit.
    pub fn with_cached_lists(mut self) -> Self {
        self.cache = Some(NeighborList::new());
        self
    }

    /// The method.
    pub fn method(&self) -> NeighborMethod {
        self.method
    }

    /// The support radius h (m).
    pub fn support_radius(&self) -> Real {
        self.support_radius
    }

    /// Rebuilds the search for new positions; `false` if the positions are not finite or
    /// spread too far for the grid.
    pub fn update(&mut self, positions: &[Vec3]) -> bool {
        let ok = self.update_search(positions);
        if let Some(mut list) = self.cache.take() {
            if ok {
                list.build(self, positions);
            } else {
                list.build(self, &[]);
            }
            self.cache = Some(list);
        }
        ok
    }

    fn update_search(&mut self, positions: &[Vec3]) -> bool {
        match self.method {
            NeighborMethod::BruteForce => positions.iter().all(|p| p.is_finite()),
            NeighborMethod::PaperBlock => self.grid.rebuild(positions),
            NeighborMethod::Exact => {
                if self.grid.rebuild(positions) {
                    return true;
                }
                // Too many fine cells: fall back, for good, to cells of edge h (which
                // still needs the cell count checked). Non-finite points fail both.
                if self.grid.cell_size() < self.support_radius {
                    self.grid = UniformGrid::new(self.support_radius);
                    return self.grid.rebuild(positions);
                }
                false
            }
        }
    }

    /// A spatially coherent order of the particles of the last [`Self::update`]: the
    /// grid's cell order ([`UniformGrid::sorted_indices`]); empty for brute force. A
    /// simulation that permutes all its per-particle arrays into this order every few
    /// steps keeps each particle's neighbours near it in memory, which the queries need
    /// once the particles no longer fit in the caches (see docs/performance.md). The
    /// order depends only on the positions, not on the number of threads.
    pub fn spatial_order(&self) -> &[u32] {
        match self.method {
            NeighborMethod::BruteForce => &[],
            _ => self.grid.sorted_indices(),
        }
    }

    /// The particles of the last [`Self::update`] in Z-order over cells of `group` grid
    /// cells ([`UniformGrid::morton_order`]); empty for brute force. `keys` is scratch.
    pub fn morton_order(&self, group: i32, keys: &mut Vec<(u64, u32)>, out: &mut Vec<u32>) {
        match self.method {
            NeighborMethod::BruteForce => out.clear(),
            _ => self.grid.morton_order(group, keys, out),
        }
    }

    /// The cached neighbours of particle `i` (itself included, in search order) if the
    /// search keeps lists and they are of `positions`, the last [`Self::update`]'s. A
    /// pass that loops over them itself, rather than through
    /// [`Self::for_each_neighbor_of`], gets its pair body inlined into the loop.
    #[inline]
    pub fn cached_neighbors(&self, i: usize, positions: &[Vec3]) -> Option<&[u32]> {
        match &self.cache {
            Some(list) if list.len() == positions.len() => Some(list.neighbors(i)),
            _ => None,
        }
    }

    /// [`Self::for_each_neighbor`] for particle `i` of the last [`Self::update`]'s
    /// `positions`, from its cached list if the search keeps lists.
    #[inline]
    pub fn for_each_neighbor_of(
        &self,
        i: usize,
        positions: &[Vec3],
        mut f: impl FnMut(usize, Vec3, Real),
    ) {
        let x_i = positions[i];
        match &self.cache {
            Some(list) if list.len() == positions.len() => {
                for &j in list.neighbors(i) {
                    let r = x_i - positions[j as usize];
                    f(j as usize, r, r.length_squared());
                }
            }
            _ => self.for_each_neighbor(x_i, positions, f),
        }
    }

    /// Calls `f(j, x_i − x_j, |x_i − x_j|²)` for each neighbour `j` of the particle at
    /// `x_i` (itself included). `positions` must be those of the last [`Self::update`].
    #[inline]
    pub fn for_each_neighbor(
        &self,
        x_i: Vec3,
        positions: &[Vec3],
        mut f: impl FnMut(usize, Vec3, Real),
    ) {
        let h2 = self.support_radius * self.support_radius;
        match self.method {
            NeighborMethod::Exact => {
                // SSE: the same lane-wise differences and the same sum order
                // ((x² + y²) + z²) as with `Vec3`, so the same bits.
                let x_a = Vec3A::from(x_i);
                self.grid
                    .for_each_row_within(x_i, self.support_radius, |index, position| {
                        for (&j, &x_j) in index.iter().zip(position) {
                            let r = x_a - x_j;
                            let q2 = r.length_squared();
                            if q2 < h2 {
                                f(j as usize, r.into(), q2);
                            }
                        }
                    })
            }
            NeighborMethod::PaperBlock => self.grid.for_each_in_cell(x_i, |j, x_j| {
                let r = x_i - x_j;
                f(j, r, r.length_squared());
            }),
            NeighborMethod::BruteForce => {
                for (j, &x_j) in positions.iter().enumerate() {
                    let r = x_i - x_j;
                    let q2 = r.length_squared();
                    if q2 < h2 {
                        f(j, r, q2);
                    }
                }
            }
        }
    }
}

/// How a method's neighbour sets differ from the exact ones.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NeighborStats {
    /// The method compared.
    pub method: NeighborMethod,
    /// Ordered pairs (i, j), i ≠ j, closer than h: the exact neighbour pairs.
    pub exact_pairs: u64,
    /// Ordered pairs (i, j), i ≠ j, the method reports.
    pub reported_pairs: u64,
    /// Exact pairs the method does not report.
    pub missed_pairs: u64,
    /// Reported pairs farther than h (visited, but the kernels give them zero weight).
    pub extra_pairs: u64,
    /// Mean number of exact neighbours per particle (itself excluded).
    pub mean_exact_neighbors: f64,
}

/// Counts the pairs that `search` misses or adds against the exact neighbour sets.
/// `search` must have been updated with `positions`.
pub fn compare_with_exact(search: &NeighborSearch, positions: &[Vec3]) -> NeighborStats {
    let mut exact = NeighborSearch::new(NeighborMethod::Exact, search.support_radius);
    let mut stats = NeighborStats {
        method: search.method,
        ..Default::default()
    };
    if !exact.update(positions) {
        return stats;
    }
    let h2 = search.support_radius * search.support_radius;
    let per_particle: Vec<[u64; 4]> = (0..positions.len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| {
            let x_i = positions[i];
            let mut reported = Vec::new();
            search.for_each_neighbor(x_i, positions, |j, _, _| {
                if j != i {
                    reported.push(j)
                }
            });
            reported.sort_unstable();
            let mut counts = [0u64; 4];
            exact.for_each_neighbor(x_i, positions, |j, _, _| {
                if j != i {
                    counts[0] += 1;
                    if reported.binary_search(&j).is_err() {
                        counts[2] += 1;
                    }
                }
            });
            counts[1] = reported.len() as u64;
            counts[3] = reported
                .iter()
                .filter(|&&j| (positions[j] - x_i).length_squared() >= h2)
                .count() as u64;
            counts
        })
        .collect();
    for c in per_particle {
        stats.exact_pairs += c[0];
        stats.reported_pairs += c[1];
        stats.missed_pairs += c[2];
        stats.extra_pairs += c[3];
    }
    stats.mean_exact_neighbors = stats.exact_pairs as f64 / positions.len().max(1) as f64;
    stats
}

#[cfg(test)]
mod tests;
