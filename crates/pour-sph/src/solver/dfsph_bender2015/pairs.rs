//! The fluid pairs the density pass stores for the solves, in one of two forms
//! ([`PairStorage`]):
//! - with their gradients ([`Pair`], 16 bytes): each pair is one aligned 16-byte lane
//!   group, so a pass loads the gradient in one instruction and works on it as a
//!   [`Vec3A`] (glam's SSE vector), with the neighbour's index in the fourth lane;
//! - as neighbour indices alone ([`Index`], 4 bytes), the gradient recomputed from the
//!   positions in every pass, as SPlisHSPlasH keeps its neighbour lists: a quarter of the
//!   memory (at a million particles the gradients are about 490 MB of the solver's 720),
//!   for a root, a division and a kernel evaluation per pair in every pass (about twice
//!   the time of a step, measured at 100k and 1M particles).
//!
//! Both give the same gradients to the bit (the same lane-wise arithmetic on the same
//! positions), so a run does not depend on the form, only its memory and speed do.
//! A pass reads the pairs through a [`PairView`], chosen once per pass by
//! [`with_pair_view!`].

use crate::kernel::CubicSpline;
use crate::math::{Real, Vec3};
use crate::preset::PairStorage;
use glam::{Vec3A, Vec4};

/// Particles per [`PairBlock`] (a power of two).
pub(super) const BLOCK: usize = 256;

/// What the density pass stores of a fluid neighbour j ≠ i.
pub(super) trait PairItem: Copy + Send + Sync {
    /// The item of neighbour `j` (at most [`Pair::MAX_INDEX`]) with V ∇W_ij = `grad`.
    fn new(j: u32, grad: Vec3) -> Self;
    /// The neighbour's index j.
    fn j(self) -> usize;
}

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

    /// V ∇W_ij as an SSE vector (its fourth lane holds the index: ignore it).
    #[inline]
    pub(super) fn grad(self) -> Vec3A {
        Vec3A::from_vec4(self.0)
    }
}

impl PairItem for Pair {
    #[inline]
    fn new(j: u32, grad: Vec3) -> Self {
        debug_assert!(j <= Self::MAX_INDEX);
        Self(Vec4::new(
            grad.x,
            grad.y,
            grad.z,
            Real::from_bits(Self::TAG | j),
        ))
    }

    #[inline]
    fn j(self) -> usize {
        (self.0.w.to_bits() & Self::MAX_INDEX) as usize
    }
}

/// A fluid neighbour j of a particle, its index alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Index(u32);

impl PairItem for Index {
    #[inline]
    fn new(j: u32, _grad: Vec3) -> Self {
        Self(j)
    }

    #[inline]
    fn j(self) -> usize {
        self.0 as usize
    }
}

/// The stored fluid pairs of [`BLOCK`] consecutive particles: the block's particle k
/// has `pairs[offsets[k]..offsets[k + 1]]`. Filled by the density pass, one block per
/// task, so one neighbour search per step finds them (each block writes only its own).
#[derive(Clone, Debug)]
pub(super) struct PairBlock<T> {
    pub(super) offsets: Vec<u32>,
    pub(super) pairs: Vec<T>,
}

impl<T> Default for PairBlock<T> {
    fn default() -> Self {
        Self {
            offsets: Vec::new(),
            pairs: Vec::new(),
        }
    }
}

impl<T: PairItem> PairBlock<T> {
    /// The pairs of the block's particle `slot`.
    #[inline]
    pub(super) fn of(&self, slot: usize) -> &[T] {
        &self.pairs[self.offsets[slot] as usize..self.offsets[slot + 1] as usize]
    }

    /// Starts the block's pairs again, keeping their memory.
    pub(super) fn clear(&mut self) {
        self.offsets.clear();
        self.pairs.clear();
        self.offsets.push(0);
    }
}

/// Appends `item`, growing the buffer by an eighth when it is full (kept out of line, so
/// that the density pass's neighbour loop stays small enough to inline).
#[inline]
pub(super) fn push_pair<T>(pairs: &mut Vec<T>, item: T) {
    if pairs.len() == pairs.capacity() {
        grow(pairs);
    }
    pairs.push(item);
}

#[cold]
#[inline(never)]
fn grow<T>(pairs: &mut Vec<T>) {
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

/// The stored pairs of all particles, in the form [`PairStorage`] chose.
#[derive(Clone, Debug)]
pub(super) enum PairStore {
    /// With V ∇W_ij.
    Gradients(Vec<PairBlock<Pair>>),
    /// Indices alone.
    Indices(Vec<PairBlock<Index>>),
}

impl Default for PairStore {
    fn default() -> Self {
        Self::Gradients(Vec::new())
    }
}

impl PairStore {
    /// Makes the store the form `storage` asks for (emptied if it was the other) with
    /// at least the blocks of `n` particles.
    pub(super) fn prepare(&mut self, storage: PairStorage, n: usize) {
        let gradients = storage == PairStorage::Gradients;
        match (gradients, &*self) {
            (true, Self::Indices(_)) => *self = Self::Gradients(Vec::new()),
            (false, Self::Gradients(_)) => *self = Self::Indices(Vec::new()),
            _ => {}
        }
        let n_blocks = n.div_ceil(BLOCK);
        match self {
            Self::Gradients(b) if b.len() < n_blocks => b.resize_with(n_blocks, Default::default),
            Self::Indices(b) if b.len() < n_blocks => b.resize_with(n_blocks, Default::default),
            _ => {}
        }
    }

    /// Blocks stored.
    pub(super) fn blocks(&self) -> usize {
        match self {
            Self::Gradients(b) => b.len(),
            Self::Indices(b) => b.len(),
        }
    }
}

/// The stored pairs as the passes read them, a block at a time.
pub(super) trait PairView: Sync {
    /// The pairs of one block of [`BLOCK`] particles.
    type Block<'a>: BlockPairs
    where
        Self: 'a;

    /// The pairs of block `b` (particles `b·BLOCK ..`).
    fn block(&self, b: usize) -> Self::Block<'_>;

    /// [`BlockPairs::for_each_gradient`] of particle `i`.
    #[inline]
    fn for_each_gradient(&self, i: usize, f: impl FnMut(usize, Vec3A)) {
        self.block(i / BLOCK).for_each_gradient(i % BLOCK, f);
    }

    /// [`BlockPairs::for_each`] of particle `i`.
    #[inline]
    fn for_each(&self, i: usize, f: impl FnMut(usize, Vec3A, Real, Vec3A)) {
        self.block(i / BLOCK).for_each(i % BLOCK, f);
    }
}

/// The pairs of one block's particles (`slot` a particle's place in its block).
pub(super) trait BlockPairs {
    /// Fluid pairs of the particle in `slot`.
    fn count(&self, slot: usize) -> usize;

    /// `f(j, V ∇W_ij)` for each fluid neighbour j ≠ i of the particle in `slot`, in the
    /// search's order (so that sums over them are the search's).
    fn for_each_gradient(&self, slot: usize, f: impl FnMut(usize, Vec3A));

    /// `f(j, x_i − x_j, |x_i − x_j|², V ∇W_ij)` for each fluid neighbour j ≠ i, the
    /// vectors as SSE vectors (their fourth lanes hold anything): r as a search with
    /// cached lists computes it.
    fn for_each(&self, slot: usize, f: impl FnMut(usize, Vec3A, Real, Vec3A));
}

/// Pairs stored with their gradients.
pub(super) struct Stored<'a> {
    pub(super) blocks: &'a [PairBlock<Pair>],
    pub(super) positions: &'a [Vec3],
}

/// One block of [`Stored`].
pub(super) struct StoredBlock<'a> {
    block: &'a PairBlock<Pair>,
    positions: &'a [Vec3],
    first: usize,
}

impl PairView for Stored<'_> {
    type Block<'a>
        = StoredBlock<'a>
    where
        Self: 'a;

    #[inline]
    fn block(&self, b: usize) -> StoredBlock<'_> {
        StoredBlock {
            block: &self.blocks[b],
            positions: self.positions,
            first: b * BLOCK,
        }
    }
}

impl BlockPairs for StoredBlock<'_> {
    #[inline]
    fn count(&self, slot: usize) -> usize {
        self.block.of(slot).len()
    }

    #[inline]
    fn for_each_gradient(&self, slot: usize, mut f: impl FnMut(usize, Vec3A)) {
        for p in self.block.of(slot) {
            f(p.j(), p.grad());
        }
    }

    #[inline]
    fn for_each(&self, slot: usize, mut f: impl FnMut(usize, Vec3A, Real, Vec3A)) {
        let x_i = Vec3A::from(self.positions[self.first + slot]);
        for p in self.block.of(slot) {
            let j = p.j();
            let r = x_i - Vec3A::from(self.positions[j]);
            f(j, r, r.length_squared(), p.grad());
        }
    }
}

/// Pairs stored as indices, the gradients recomputed as the density pass computed them.
pub(super) struct Recomputed<'a> {
    pub(super) blocks: &'a [PairBlock<Index>],
    pub(super) positions: &'a [Vec3],
    pub(super) kernel: &'a CubicSpline,
    /// The rest volume V = m/ρ0 (m³).
    pub(super) volume: Real,
}

/// One block of [`Recomputed`].
pub(super) struct RecomputedBlock<'a> {
    block: &'a PairBlock<Index>,
    view: &'a Recomputed<'a>,
    first: usize,
}

impl<'v> PairView for Recomputed<'v> {
    type Block<'a>
        = RecomputedBlock<'a>
    where
        Self: 'a;

    #[inline]
    fn block(&self, b: usize) -> RecomputedBlock<'_> {
        RecomputedBlock {
            block: &self.blocks[b],
            view: self,
            first: b * BLOCK,
        }
    }
}

impl BlockPairs for RecomputedBlock<'_> {
    #[inline]
    fn count(&self, slot: usize) -> usize {
        self.block.of(slot).len()
    }

    #[inline]
    fn for_each_gradient(&self, slot: usize, mut f: impl FnMut(usize, Vec3A)) {
        self.for_each(slot, |j, _, _, grad| f(j, grad));
    }

    #[inline]
    fn for_each(&self, slot: usize, mut f: impl FnMut(usize, Vec3A, Real, Vec3A)) {
        let Recomputed {
            positions,
            kernel,
            volume,
            ..
        } = *self.view;
        let x_i = Vec3A::from(positions[self.first + slot]);
        for p in self.block.of(slot) {
            let j = p.j();
            let r = x_i - Vec3A::from(positions[j]);
            let q2 = r.length_squared();
            f(j, r, q2, kernel.gradient_a(r, q2.sqrt()) * volume);
        }
    }
}

/// Runs `$body` with `$view` bound to the [`PairView`] of `$store` (a `&PairStore`) over
/// `$positions`, with `$kernel` and the rest volume `$volume` for recomputed gradients:
/// the body is compiled once for each form.
macro_rules! with_pair_view {
    ($store:expr, $positions:expr, $kernel:expr, $volume:expr, |$view:ident| $body:expr) => {
        match $store {
            $crate::solver::dfsph_bender2015::pairs::PairStore::Gradients(blocks) => {
                let $view = &$crate::solver::dfsph_bender2015::pairs::Stored {
                    blocks,
                    positions: $positions,
                };
                $body
            }
            $crate::solver::dfsph_bender2015::pairs::PairStore::Indices(blocks) => {
                let $view = &$crate::solver::dfsph_bender2015::pairs::Recomputed {
                    blocks,
                    positions: $positions,
                    kernel: $kernel,
                    volume: $volume,
                };
                $body
            }
        }
    };
}
pub(super) use with_pair_view;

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
        assert_eq!(std::mem::size_of::<Index>(), 4);
    }

    /// A recomputed gradient is the density pass's (`CubicSpline::gradient` on the
    /// search's r and |r|²) to the bit, over the whole support and beyond.
    #[test]
    fn recomputed_gradients_are_the_stored_ones() {
        let kernel = CubicSpline::new(0.04);
        let volume = 8.0e-6;
        let x_i = Vec3::new(0.013, -0.271, 0.5);
        let mut positions = vec![x_i];
        for k in 0..4000u32 {
            let t = k as Real * 0.618_034;
            let d = Vec3::new(t.sin(), (1.7 * t).cos(), (2.3 * t).sin()) * (0.047 * (t.fract()));
            positions.push(x_i + d);
        }
        let mut stored = PairBlock::<Pair>::default();
        let mut indices = PairBlock::<Index>::default();
        stored.clear();
        indices.clear();
        for (j, &x_j) in positions.iter().enumerate().skip(1) {
            let r = x_i - x_j;
            let g = kernel.gradient(r, r.length_squared().sqrt()) * volume;
            push_pair(&mut stored.pairs, Pair::new(j as u32, g));
            push_pair(&mut indices.pairs, Index::new(j as u32, g));
        }
        stored.offsets.push(stored.pairs.len() as u32);
        indices.offsets.push(indices.pairs.len() as u32);
        let (stored, indices) = ([stored], [indices]);
        let a = Stored {
            blocks: &stored,
            positions: &positions,
        };
        let b = Recomputed {
            blocks: &indices,
            positions: &positions,
            kernel: &kernel,
            volume,
        };
        let bits = |j: usize, r: Vec3A, q2: Real, g: Vec3A| {
            let b = |v: Vec3A| v.to_array().map(f32::to_bits);
            (j, b(r), q2.to_bits(), b(g))
        };
        let (mut from_a, mut from_b) = (Vec::new(), Vec::new());
        a.block(0)
            .for_each(0, |j, r, q2, g| from_a.push(bits(j, r, q2, g)));
        b.block(0)
            .for_each(0, |j, r, q2, g| from_b.push(bits(j, r, q2, g)));
        assert_eq!(from_a.len(), 4000);
        assert_eq!(from_a, from_b);
        assert!(from_a.iter().any(|p| p.3 != [0; 3]));
        assert_eq!(a.block(0).count(0), b.block(0).count(0));
    }
}
