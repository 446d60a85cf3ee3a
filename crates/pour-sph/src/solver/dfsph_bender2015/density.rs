//! DFSPH's density pass: densities, the factors α_i and the stored fluid pairs, from one
//! neighbour search per particle ([`Dfsph::compute_density_and_factor`]).

use super::pairs::{BLOCK, PairBlock, PairItem, PairStore, push_pair};
use super::{Dfsph, FULL_NEIGHBOURHOOD, MAX_PARTICLES};
use crate::boundary::FluidBoundary;
use crate::math::Vec3;
use crate::neighbors::NeighborSearch;
use crate::particles::Particles;
use rayon::prelude::*;

impl Dfsph {
    /// Densities ρ_i (into `particles.density`) and the factors α_i for the current
    /// positions, and the fluid pairs for the solves (with their gradients or as indices,
    /// [`crate::preset::PairStorage`]); `search` must be updated with the positions.
    ///
    /// One neighbour search per particle does it all: the pairs are appended to their
    /// block's buffer as they are found (blocks of 256 particles, compact: memory
    /// follows the mean neighbour count; a fixed stride took 948 MiB at a million
    /// particles). The buffers are kept and grow by an eighth when full, so a running
    /// simulation allocates only when the neighbour counts exceed all earlier ones.
    pub fn compute_density_and_factor(
        &mut self,
        particles: &mut Particles,
        search: &NeighborSearch,
        boundary: &impl FluidBoundary,
    ) {
        let n = particles.len();
        assert!(
            n <= MAX_PARTICLES,
            "DFSPH stores neighbour indices in 23 bits: at most 2^23 particles, not {n}"
        );
        self.resize(n);
        self.contact_share = boundary.rest_contact_share();
        self.pairs.prepare(self.params.pair_storage, n);
        let n_blocks = n.div_ceil(BLOCK);
        let k = &self.kernel;
        let v = self.rest_volume();
        let rho0 = self.params.rest_density_kg_m3;
        let m = self.params.particle_mass_kg();
        let positions = &particles.position;
        // The one pass, compiled for each form of the stored pairs.
        macro_rules! density_pass {
            ($blocks:expr) => {
                $blocks[..n_blocks]
                    .par_iter_mut()
                    .zip(self.alpha.par_chunks_mut(BLOCK))
                    .zip(self.density_hat.par_chunks_mut(BLOCK))
                    .zip(self.neighbour_count.par_chunks_mut(BLOCK))
                    .zip(particles.density.par_chunks_mut(BLOCK))
                    .zip(self.boundary_gradient.par_chunks_mut(BLOCK))
                    .zip(self.volume.par_chunks_mut(BLOCK))
                    .zip(self.boundary_flux.par_chunks_mut(BLOCK))
                    .zip(self.boundary_share.par_chunks_mut(BLOCK))
                    .zip(self.boundary_rise.par_chunks_mut(BLOCK))
                    .enumerate()
                    .for_each(
                        |(
                            b,
                            (
                                (
                                    (
                                        ((((((block, alpha), rho_hat), count), rho), b_grad), vol),
                                        b_flux,
                                    ),
                                    b_share,
                                ),
                                b_rise,
                            ),
                        )| {
                            block.clear();
                            let PairBlock { offsets, pairs } = block;
                            for (slot, alpha) in alpha.iter_mut().enumerate() {
                                let i = b * BLOCK + slot;
                                let x_i = positions[i];
                                let (mut sum, mut grad, mut grad_sq, mut total) =
                                    (0.0, Vec3::ZERO, 0.0, 0u32);
                                search.for_each_neighbor_of(i, positions, |j, r, q2| {
                                    let len = q2.sqrt();
                                    sum += v * k.value(len);
                                    total += 1;
                                    if j != i {
                                        let g = k.gradient(r, len) * v;
                                        grad += g;
                                        grad_sq += g.length_squared();
                                        push_pair(pairs, PairItem::new(j as u32, g));
                                    }
                                });
                                offsets.push(pairs.len() as u32);
                                let walls = boundary.sample(x_i);
                                let g_b = walls.gradient;
                                sum += walls.density_hat;
                                // The walls count as the neighbours their share stands for.
                                total += (walls.density_hat * FULL_NEIGHBOURHOOD).round() as u32;
                                b_flux[slot] = walls.flux_per_s;
                                b_share[slot] = walls.density_hat;
                                b_rise[slot] = walls.pressure_rise;
                                let denominator = (grad + g_b).length_squared() + grad_sq;
                                *alpha = if denominator > 1.0e-6 {
                                    1.0 / denominator
                                } else {
                                    0.0
                                };
                                rho_hat[slot] = sum;
                                count[slot] = total;
                                rho[slot] = rho0 * sum;
                                vol[slot] = m / rho[slot];
                                b_grad[slot] = g_b;
                            }
                        },
                    )
            };
        }
        match &mut self.pairs {
            PairStore::Gradients(blocks) => density_pass!(blocks),
            PairStore::Indices(blocks) => density_pass!(blocks),
        }
    }
}
