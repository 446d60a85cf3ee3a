//! Cached neighbour lists: the neighbours of every particle, found once per step and
//! read by every pass of that step.
//!
//! The particles are cut into blocks of [`LIST_BLOCK`] consecutive indices; each block
//! owns its neighbour indices and the offsets of its particles into them, so the blocks
//! are filled in parallel in one pass, with no second pass to count and no copy into one
//! array. A particle's neighbours are in the order [`NeighborSearch::for_each_neighbor`]
//! visits them, itself included. The block buffers are kept across builds and only grow,
//! so a running simulation does not allocate here.

use super::NeighborSearch;
use crate::math::Vec3;
use rayon::prelude::*;

/// Particles per block of a [`NeighborList`] (a power of two).
pub const LIST_BLOCK: usize = 1024;

#[derive(Clone, Debug, Default)]
struct Block {
    /// `offsets[k]..offsets[k + 1]` are the neighbours of the block's particle `k`.
    offsets: Vec<u32>,
    /// Neighbour indices of the block's particles, one after the other.
    neighbors: Vec<u32>,
}

/// The neighbours of every particle, in compressed rows (CSR) per block of particles.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    blocks: Vec<Block>,
    len: usize,
}

impl NeighborList {
    /// An empty list.
    pub fn new() -> Self {
        Self::default()
    }

    /// Finds the neighbours of every particle of `positions` with `search`, which must
    /// have been updated with `positions`. The result does not depend on the number of
    /// threads.
    pub fn build(&mut self, search: &NeighborSearch, positions: &[Vec3]) {
        let n_blocks = positions.len().div_ceil(LIST_BLOCK);
        if self.blocks.len() < n_blocks {
            self.blocks.resize_with(n_blocks, Block::default);
        }
        self.len = positions.len();
        self.blocks[..n_blocks]
            .par_iter_mut()
            .zip(positions.par_chunks(LIST_BLOCK))
            .for_each(|(block, xs)| {
                block.offsets.clear();
                block.neighbors.clear();
                block.offsets.push(0);
                for &x in xs {
                    search.for_each_neighbor(x, positions, |j, _, _| {
                        block.neighbors.push(j as u32);
                    });
                    block.offsets.push(block.neighbors.len() as u32);
                }
            });
    }

    /// Number of particles listed.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no particle is listed.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The neighbours of particle `i` (itself included), in search order.
    #[inline]
    pub fn neighbors(&self, i: usize) -> &[u32] {
        let block = &self.blocks[i / LIST_BLOCK];
        let k = i % LIST_BLOCK;
        &block.neighbors[block.offsets[k] as usize..block.offsets[k + 1] as usize]
    }

    /// Total number of (i, j) entries, self pairs included.
    pub fn pair_count(&self) -> usize {
        let n_blocks = self.len.div_ceil(LIST_BLOCK);
        self.blocks[..n_blocks]
            .iter()
            .map(|b| b.neighbors.len())
            .sum()
    }

    /// Bytes held by the list's buffers (capacity, not length).
    pub fn heap_bytes(&self) -> usize {
        self.blocks
            .iter()
            .map(|b| 4 * (b.offsets.capacity() + b.neighbors.capacity()))
            .sum::<usize>()
            + self.blocks.capacity() * std::mem::size_of::<Block>()
    }
}
