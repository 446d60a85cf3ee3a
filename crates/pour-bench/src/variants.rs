//! Prototypes of the exact neighbour query, timed against each other in one process run
//! (alternating, so that all see the same machine state) on the dam-break positions:
//! the cell edge (h or h/2) and the inner loop over a row of candidates (a branch per
//! candidate, or the hits gathered branch-free first). They use only the public
//! [`UniformGrid::for_each_row_within`], so the engine's own query is one of them.
//!
//! Also timed, for the solvers: two passes that each query the grid (as the `paper` step
//! does) against one [`NeighborList`] build and two passes over it; and the engine's
//! query on the same particles in a random order (a simulation's order after mixing,
//! without reordering).

use crate::cases::dam_break_column;
use crate::stats::{median, pool, timed};
use glam::Vec3;
use pour_sph::neighbors::{NeighborList, NeighborMethod, NeighborSearch, UniformGrid};
use rayon::prelude::*;

/// Options of `pour-bench variants`.
#[derive(clap::Args)]
pub struct VariantArgs {
    /// Particle counts to run.
    #[arg(long, value_delimiter = ',', default_values_t = [100_000])]
    pub sizes: Vec<usize>,
    /// Threads of the rayon pool.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Timed repetitions per variant.
    #[arg(long, default_value_t = 15)]
    pub reps: usize,
    /// Rest spacing of the particles (m); the search radius is twice this.
    #[arg(long, default_value_t = 0.025)]
    pub spacing: f32,
}

/// One query per particle with a branch per candidate.
fn pass_branchy(grid: &UniformGrid, positions: &[Vec3], h: f32) -> (u64, f64) {
    let h2 = h * h;
    fold(positions, |x_i, c, s| {
        let x_a = glam::Vec3A::from(x_i);
        grid.for_each_row_within(x_i, h, |index, position| {
            for (&_j, &x_j) in index.iter().zip(position) {
                let q2 = (x_a - x_j).length_squared();
                if q2 < h2 {
                    *c += 1;
                    *s += q2;
                }
            }
        })
    })
}

/// One query per particle, the hits of a row gathered without branches, then visited.
fn pass_gathered(grid: &UniformGrid, positions: &[Vec3], h: f32) -> (u64, f64) {
    let h2 = h * h;
    fold(positions, |x_i, c, s| {
        let x_a = glam::Vec3A::from(x_i);
        grid.for_each_row_within(x_i, h, |index, position| {
            for (index, position) in index.chunks(32).zip(position.chunks(32)) {
                let mut hits = [0u8; 32];
                let mut n = 0;
                for (k, &x_j) in position.iter().enumerate() {
                    hits[n] = k as u8;
                    n += ((x_a - x_j).length_squared() < h2) as usize;
                }
                for &k in &hits[..n] {
                    let q2 = (x_a - position[k as usize]).length_squared();
                    std::hint::black_box(index[k as usize]);
                    *c += 1;
                    *s += q2;
                }
            }
        })
    })
}

/// The engine's own query, [`NeighborSearch::for_each_neighbor`].
fn pass_engine(search: &NeighborSearch, positions: &[Vec3]) -> (u64, f64) {
    fold(positions, |x_i, c, s| {
        search.for_each_neighbor(x_i, positions, |_, _, q2| {
            *c += 1;
            *s += q2;
        })
    })
}

/// A pass over cached lists, reading the neighbours' positions.
fn pass_list(list: &NeighborList, positions: &[Vec3]) -> (u64, f64) {
    positions
        .par_iter()
        .enumerate()
        .with_min_len(512)
        .map(|(i, &x_i)| {
            let (mut c, mut s) = (0u64, 0.0f32);
            for &j in list.neighbors(i) {
                c += 1;
                s += (x_i - positions[j as usize]).length_squared();
            }
            (c, s as f64)
        })
        .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// The particles in a random order (a fixed permutation).
fn shuffled(positions: &[Vec3]) -> Vec<Vec3> {
    let mut order: Vec<(u64, usize)> = (0..positions.len())
        .map(|i| {
            (
                (i as u64)
                    .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    .rotate_left(17),
                i,
            )
        })
        .collect();
    order.sort_unstable();
    order.into_iter().map(|(_, i)| positions[i]).collect()
}

fn fold(positions: &[Vec3], query: impl Fn(Vec3, &mut u64, &mut f32) + Sync) -> (u64, f64) {
    positions
        .par_iter()
        .with_min_len(512)
        .map(|&x| {
            let (mut c, mut s) = (0u64, 0.0f32);
            query(x, &mut c, &mut s);
            (c, s as f64)
        })
        .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// Runs the prototypes and prints min and median per variant.
pub fn run(args: &VariantArgs) -> anyhow::Result<()> {
    let h = 2.0 * args.spacing;
    let names = [
        "engine for_each_neighbor",
        "cell h, branch",
        "cell h, gathered",
        "cell h/2, branch",
        "cell h/2, gathered",
        "cell h/3, branch",
        "2 passes, each querying",
        "list build + 2 passes over it",
        "engine, random particle order",
        "engine, random order permuted to the grid's",
    ];
    println!("| particles | threads | variant | min (ms) | median (ms) | pairs |");
    println!("|---:|---:|---|---:|---:|---:|");
    for &n in &args.sizes {
        let positions = dam_break_column(n, args.spacing);
        let mut search = NeighborSearch::new(NeighborMethod::Exact, h);
        let mut grids = [
            UniformGrid::new(h),
            UniformGrid::new(h / 2.0),
            UniformGrid::new(h / 3.0),
        ];
        search.update(&positions);
        let mut list = NeighborList::new();
        let random = shuffled(&positions);
        let mut random_search = NeighborSearch::new(NeighborMethod::Exact, h);
        random_search.update(&random);
        let reordered: Vec<Vec3> = random_search
            .spatial_order()
            .iter()
            .map(|&i| random[i as usize])
            .collect();
        let mut reordered_search = NeighborSearch::new(NeighborMethod::Exact, h);
        reordered_search.update(&reordered);
        for g in &mut grids {
            g.rebuild(&positions);
        }
        let mut times = vec![Vec::new(); names.len()];
        let mut pairs = [0u64; 10];
        pool(args.threads)?.install(|| {
            for _ in 0..=args.reps {
                let runs: [&dyn Fn() -> (u64, f64); 6] = [
                    &|| pass_engine(&search, &positions),
                    &|| pass_branchy(&grids[0], &positions, h),
                    &|| pass_gathered(&grids[0], &positions, h),
                    &|| pass_branchy(&grids[1], &positions, h),
                    &|| pass_gathered(&grids[1], &positions, h),
                    &|| pass_branchy(&grids[2], &positions, h),
                ];
                for (k, run) in runs.iter().enumerate() {
                    let ((p, s), t) = timed(run);
                    std::hint::black_box(s);
                    pairs[k] = p;
                    times[k].push(t);
                }
                let ((p, s), t) = timed(|| {
                    let a = pass_engine(&search, &positions);
                    let b = pass_engine(&search, &positions);
                    (a.0, a.1 + b.1)
                });
                std::hint::black_box(s);
                (pairs[6], times[6]) = (p, [&times[6][..], &[t]].concat());
                let ((p, s), t) = timed(|| {
                    list.build(&search, &positions);
                    let a = pass_list(&list, &positions);
                    let b = pass_list(&list, &positions);
                    (a.0, a.1 + b.1)
                });
                std::hint::black_box(s);
                (pairs[7], times[7]) = (p, [&times[7][..], &[t]].concat());
                let ((p, s), t) = timed(|| pass_engine(&random_search, &random));
                std::hint::black_box(s);
                (pairs[8], times[8]) = (p, [&times[8][..], &[t]].concat());
                let ((p, s), t) = timed(|| pass_engine(&reordered_search, &reordered));
                std::hint::black_box(s);
                (pairs[9], times[9]) = (p, [&times[9][..], &[t]].concat());
            }
        });
        for (k, name) in names.iter().enumerate() {
            let t = &times[k][1..];
            let min = t.iter().copied().fold(f64::INFINITY, f64::min);
            println!(
                "| {} | {} | {name} | {:.2} | {:.2} | {} |",
                positions.len(),
                args.threads,
                1e3 * min,
                1e3 * median(t),
                pairs[k]
            );
        }
    }
    Ok(())
}
