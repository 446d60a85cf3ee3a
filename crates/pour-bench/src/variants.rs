//! Prototypes of the exact neighbour query, timed against each other in one process run
//! (alternating, so that all see the same machine state) on the dam-break positions:
//! the cell edge (h or h/2) and the inner loop over a row of candidates (a branch per
//! candidate, or the hits gathered branch-free first). They use only the public
//! [`UniformGrid::for_each_row_within`], so the engine's own query is one of them.

use crate::cases::dam_break_column;
use crate::stats::{median, pool, timed};
use glam::Vec3;
use pour::neighbors::{NeighborMethod, NeighborSearch, UniformGrid};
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
        grid.for_each_row_within(x_i, h, |index, position| {
            for (&_j, &x_j) in index.iter().zip(position) {
                let q2 = (x_i - x_j).length_squared();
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
        grid.for_each_row_within(x_i, h, |index, position| {
            for (index, position) in index.chunks(32).zip(position.chunks(32)) {
                let mut hits = [0u8; 32];
                let mut n = 0;
                for (k, &x_j) in position.iter().enumerate() {
                    hits[n] = k as u8;
                    n += ((x_i - x_j).length_squared() < h2) as usize;
                }
                for &k in &hits[..n] {
                    let q2 = (x_i - position[k as usize]).length_squared();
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
        for g in &mut grids {
            g.rebuild(&positions);
        }
        let mut times = vec![Vec::new(); names.len()];
        let mut pairs = [0u64; 6];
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
