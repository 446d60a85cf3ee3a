//! The fluid pairs the density pass stores for the solves, packed for SIMD: each pair is
//! one aligned 16-byte lane group, so a pass loads the gradient in one instruction and
//! works on it as a [`Vec3A`] (glam's SSE vector), with the neighbour's index in the
//! fourth lane.

use crate::math::{Real, Vec3};
use glam::{Vec3A, Vec4};

/// Particles per [`PairBlock`] (a power of two).
pub(super) const BLOCK: usize = 256;

/// A fluid neighbour j of a particle i and V ∇W(x_i − x_j) (1/m), in 16 aligned bytes:
/// x, y, z the gradient, w the bits `TAG | j`. That w is a float in [1, 2) (never
/// denormal, infinite or NaN), so the vector arithmetic on the whole lane group costs
/// nothing extra, and the passes ignore that lane (dot products over x, y, z; a
/// [`Vec3A`]'s fourth lane is unused).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Pair(Vec4);

impl Pair {
    /// The exponent bits of 1.0: w = 1 + j/2²³.
    const TAG: u32 = 0x3F80_0000;
    /// The largest neighbour index the mantissa holds (2²³ − 1).
    pub(super) const MAX_INDEX: u32 = 0x007F_FFFF;

    /// The pair of neighbour `j` (at most [`Self::MAX_INDEX`]) with V ∇W_ij = `grad`.
    #[inline]
    pub(super) fn new(j: u32, grad: Vec3) -> Self {
        debug_assert!(j <= Self::MAX_INDEX);
        Self(Vec4::new(
            grad.x,
            grad.y,
            grad.z,
            Real::from_bits(Self::TAG | j),
        ))
    }

    /// The neighbour's index j.
    #[inline]
    pub(super) fn j(self) -> usize {
        (self.0.w.to_bits() & Self::MAX_INDEX) as usize
    }

    /// V ∇W_ij as an SSE vector (its fourth lane holds the index: ignore it).
    #[inline]
    pub(super) fn grad(self) -> Vec3A {
        Vec3A::from_vec4(self.0)
    }
}

/// The stored fluid pairs of [`BLOCK`] consecutive particles: the block's particle k
/// has `pairs[offsets[k]..offsets[k + 1]]`. Filled by the density pass, one block per
/// task, so one neighbour search per step finds them (each block writes only its own).
#[derive(Clone, Debug, Default)]
pub(super) struct PairBlock {
    pub(super) offsets: Vec<u32>,
    pub(super) pairs: Vec<Pair>,
}

impl PairBlock {
    /// The pairs of the block's particle `slot`.
    #[inline]
    pub(super) fn of(&self, slot: usize) -> &[Pair] {
        &self.pairs[self.offsets[slot] as usize..self.offsets[slot + 1] as usize]
    }
}

/// The stored fluid pairs of each particle as a neighbour iteration: `f(j, x_i − x_j,
/// |x_i − x_j|², V ∇W_ij)` for each j ≠ i, with r computed as a search with cached
/// lists computes it and the stored gradient.
pub(super) struct PairsOf<'a> {
    pub(super) blocks: &'a [PairBlock],
    pub(super) positions: &'a [Vec3],
}

impl PairsOf<'_> {
    /// The pairs of particle `i`.
    #[inline]
    pub(super) fn of(&self, i: usize) -> &[Pair] {
        pairs_of(self.blocks, i)
    }

    /// `f(j, x_i − x_j, |x_i − x_j|², V ∇W_ij)` for each j ≠ i, the vectors as SSE
    /// vectors (their fourth lanes hold anything): r as a search with cached lists
    /// computes it, and the stored gradient.
    #[inline]
    pub(super) fn for_each(&self, i: usize, mut f: impl FnMut(usize, Vec3A, Real, Vec3A)) {
        let x_i = Vec3A::from(self.positions[i]);
        for p in self.of(i) {
            let j = p.j();
            let r = x_i - Vec3A::from(self.positions[j]);
            f(j, r, r.length_squared(), p.grad());
        }
    }
}

/// Appends `pair`, growing the buffer by an eighth when it is full (kept out of line,
/// so that the density pass's neighbour loop stays small enough to inline).
#[inline]
pub(super) fn push_pair(pairs: &mut Vec<Pair>, pair: Pair) {
    if pairs.len() == pairs.capacity() {
        grow(pairs);
    }
    pairs.push(pair);
}

#[cold]
#[inline(never)]
fn grow(pairs: &mut Vec<Pair>) {
    // A first fill starts at 24 pairs per particle (a liquid at rest has 26-32 at
    // h = 2s), so that it does not reallocate dozens of times and leave the heap
    // fragmented (+11 MiB peak at 100k particles with the eighths alone).
    let more = if pairs.capacity() == 0 {
        24 * BLOCK
    } else {
        pairs.len() / 8 + 64
    };
    pairs.reserve_exact(more);
}

/// The pairs of particle `i` in `blocks`.
#[inline]
pub(super) fn pairs_of(blocks: &[PairBlock], i: usize) -> &[Pair] {
    blocks[i / BLOCK].of(i % BLOCK)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The index and the gradient come back bit for bit, up to the largest index.
    #[test]
    fn a_pair_keeps_its_index_and_gradient() {
        let grad = Vec3::new(-1.5e-3, 2.0e7, -0.0);
        for j in [0, 1, 12_345, Pair::MAX_INDEX] {
            let p = Pair::new(j, grad);
            assert_eq!(p.j(), j as usize);
            assert_eq!(
                Vec3::from(p.grad()).to_array().map(f32::to_bits),
                grad.to_array().map(f32::to_bits)
            );
            assert_eq!(Vec3::from(p.grad()), grad);
            assert!(p.0.w.is_normal());
        }
        assert_eq!(std::mem::size_of::<Pair>(), 16);
    }
}
