//! Neighbour search alone: pour's exact grid against `splashsurf_lib`'s neighbourhood
//! search on the same dam-break positions and the same search radius, run alternately so
//! that all see the same machine state, in a pool of 1 and of 2 threads.
//!
//! Timed per repetition, each from the positions alone:
//! - `pour build`: [`NeighborSearch::update`] (the grid).
//! - `pour pass`: the grid and one query per particle that visits every neighbour and
//!   accumulates its count and squared distance (what a solver pass does).
//! - `pour list`: the grid and the cached neighbour lists ([`NeighborList::build`]).
//! - `splashsurf par`: `neighborhood_search_spatial_hashing_parallel` (a `Vec<Vec<usize>>`,
//!   reused across repetitions as its in-place interface allows).
//! - `splashsurf flat`: `neighborhood_search_spatial_hashing_flat`, sequential, so only at
//!   one thread.
//!
//! Both libraries build lists without the particle itself; pour's include it, so its pair
//! counts are reported less one per particle.

use crate::cases::dam_break_column;
use crate::stats::{median, pool, timed};
use pour_sph::neighbors::{NeighborList, NeighborMethod, NeighborSearch};
use rayon::prelude::*;
use splashsurf_lib::Aabb3d;
use splashsurf_lib::nalgebra::Vector3;
use splashsurf_lib::neighborhood_search::{
    FlatNeighborhoodList, neighborhood_search_spatial_hashing_flat,
    neighborhood_search_spatial_hashing_parallel,
};

/// Options of `pour-bench neighbors`.
#[derive(clap::Args)]
pub struct NeighborArgs {
    /// Particle counts to run (approximate: the column's side is rounded).
    #[arg(long, value_delimiter = ',', default_values_t = [10_000, 100_000, 1_000_000])]
    pub sizes: Vec<usize>,
    /// Thread counts, each in its own rayon pool.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 2])]
    pub threads: Vec<usize>,
    /// Timed repetitions per variant (after one warm-up run each).
    #[arg(long, default_value_t = 7)]
    pub reps: usize,
    /// Rest spacing of the particles (m); the search radius is twice this.
    #[arg(long, default_value_t = 0.025)]
    pub spacing: f32,
}

const VARIANTS: [&str; 5] = [
    "pour build",
    "pour pass",
    "pour list",
    "splashsurf par",
    "splashsurf flat",
];

struct Row {
    particles: usize,
    threads: usize,
    /// Times of each variant (s); empty where not run.
    times: [Vec<f64>; 5],
    /// Neighbour pairs (i ≠ j) each variant found; 0 where it finds none.
    pairs: [u64; 5],
    /// Bytes held by pour's neighbour lists.
    list_bytes: usize,
}

/// Runs the comparison and prints a table and one JSON line per size and thread count.
pub fn run(args: &NeighborArgs) -> anyhow::Result<()> {
    let h = 2.0 * args.spacing;
    println!(
        "neighbour search, dam-break column, spacing {} m, search radius {h} m, {} repetitions",
        args.spacing, args.reps
    );
    let mut rows = Vec::new();
    for &n in &args.sizes {
        let positions = dam_break_column(n, args.spacing);
        let splash_positions: Vec<Vector3<f32>> = positions
            .iter()
            .map(|p| Vector3::new(p.x, p.y, p.z))
            .collect();
        let mut domain = Aabb3d::par_from_points(&splash_positions);
        domain.grow_uniformly(h);
        for &threads in &args.threads {
            let mut search = NeighborSearch::new(NeighborMethod::Exact, h);
            let mut list = NeighborList::new();
            let mut splash_lists: Vec<Vec<usize>> = Vec::new();
            let mut splash_flat = FlatNeighborhoodList::default();
            let mut row = Row {
                particles: positions.len(),
                threads,
                times: Default::default(),
                pairs: [0; 5],
                list_bytes: 0,
            };
            let n_self = positions.len() as u64;
            pool(threads)?.install(|| {
                for rep in 0..=args.reps {
                    let mut t = [f64::NAN; 5];
                    (_, t[0]) = timed(|| search.update(&positions));
                    let (pairs, t1) = timed(|| {
                        search.update(&positions);
                        full_pass(&search, &positions)
                    });
                    t[1] = t1;
                    row.pairs[1] = pairs - n_self;
                    (_, t[2]) = timed(|| {
                        search.update(&positions);
                        list.build(&search, &positions);
                    });
                    row.pairs[2] = list.pair_count() as u64 - n_self;
                    (_, t[3]) = timed(|| {
                        neighborhood_search_spatial_hashing_parallel::<i64, f32>(
                            &domain,
                            &splash_positions,
                            h,
                            &mut splash_lists,
                        )
                    });
                    row.pairs[3] = splash_lists.iter().map(|l| l.len() as u64).sum();
                    if threads == 1 {
                        (_, t[4]) = timed(|| {
                            neighborhood_search_spatial_hashing_flat::<i64, f32>(
                                &domain,
                                &splash_positions,
                                h,
                                &mut splash_flat,
                            )
                        });
                        row.pairs[4] = splash_flat.neighbors.len() as u64;
                    }
                    if rep > 0 {
                        for (k, &tk) in t.iter().enumerate() {
                            if tk.is_finite() {
                                row.times[k].push(tk);
                            }
                        }
                    }
                }
            });
            row.list_bytes = list.heap_bytes();
            rows.push(row);
        }
    }
    print_table(&rows);
    Ok(())
}

/// One query per particle visiting every neighbour; returns the pairs found (self
/// included) and folds the distances in so that nothing is optimised away.
fn full_pass(search: &NeighborSearch, positions: &[glam::Vec3]) -> u64 {
    let (pairs, sum) = positions
        .par_iter()
        .with_min_len(512)
        .map(|&x| {
            let (mut c, mut s) = (0u64, 0.0f32);
            search.for_each_neighbor(x, positions, |_, _, q2| {
                c += 1;
                s += q2;
            });
            (c, s as f64)
        })
        .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    std::hint::black_box(sum);
    pairs
}

fn print_table(rows: &[Row]) {
    println!();
    println!(
        "| particles | threads | pour build (ms) | pour pass (ms) | pour list (ms) | splashsurf par (ms) | splashsurf flat (ms) | pass / splashsurf | list / splashsurf | pairs | pour list (MiB) |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut json = Vec::new();
    for r in rows {
        let med: Vec<f64> = r.times.iter().map(|t| median(t)).collect();
        // The peer's best time at this thread count.
        let peer = if med[4].is_finite() {
            med[3].min(med[4])
        } else {
            med[3]
        };
        let ms = |v: f64| {
            if v.is_finite() {
                format!("{:.2}", 1e3 * v)
            } else {
                "–".to_string()
            }
        };
        let agree = r.pairs[1] == r.pairs[2]
            && r.pairs[1] == r.pairs[3]
            && (r.pairs[4] == 0 || r.pairs[4] == r.pairs[1]);
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.3} | {:.3} | {}{} | {:.1} |",
            r.particles,
            r.threads,
            ms(med[0]),
            ms(med[1]),
            ms(med[2]),
            ms(med[3]),
            ms(med[4]),
            med[1] / peer,
            med[2] / peer,
            r.pairs[1],
            if agree { "" } else { " (counts differ)" },
            r.list_bytes as f64 / (1 << 20) as f64,
        );
        let mut line = serde_json::json!({
            "bench": "neighbors",
            "particles": r.particles,
            "threads": r.threads,
            "ratio_pass_over_splashsurf": med[1] / peer,
            "ratio_list_over_splashsurf": med[2] / peer,
            "pairs": r.pairs,
            "pour_list_bytes": r.list_bytes,
        });
        for (k, name) in VARIANTS.iter().enumerate() {
            let key = name.replace(' ', "_");
            if med[k].is_finite() {
                line[format!("{key}_median_s")] = serde_json::json!(med[k]);
                line[format!("{key}_times_s")] = serde_json::json!(r.times[k]);
            }
        }
        json.push(line);
    }
    println!();
    for line in json {
        println!("{line}");
    }
}
