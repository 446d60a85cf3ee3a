use super::*;
use proptest::prelude::*;

fn neighbor_sets(search: &NeighborSearch, positions: &[Vec3]) -> Vec<Vec<usize>> {
    positions
        .iter()
        .map(|&x| {
            let mut v = Vec::new();
            search.for_each_neighbor(x, positions, |j, _, _| v.push(j));
            v.sort_unstable();
            v
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn exact_grid_equals_brute_force(
        pts in prop::collection::vec((-1.0f32..1.0, -1.0f32..1.0, -0.5f32..0.5), 0..400),
        h in 0.02f32..0.5,
        shift in -10.0f32..10.0,
    ) {
        let positions: Vec<Vec3> = pts.into_iter().map(|(x, y, z)| Vec3::new(x + shift, y, z)).collect();
        let mut grid = NeighborSearch::new(NeighborMethod::Exact, h);
        let mut brute = NeighborSearch::new(NeighborMethod::BruteForce, h);
        prop_assert!(grid.update(&positions));
        prop_assert!(brute.update(&positions));
        prop_assert_eq!(neighbor_sets(&grid, &positions), neighbor_sets(&brute, &positions));
    }
}

#[test]
fn grid_handles_points_on_cell_faces_and_duplicates() {
    let h = 0.1;
    let mut positions = Vec::new();
    for i in 0..5 {
        for j in 0..5 {
            positions.push(Vec3::new(i as f32 * h, j as f32 * h, 0.0));
            positions.push(Vec3::new(i as f32 * h, j as f32 * h, 0.0));
        }
    }
    let mut grid = NeighborSearch::new(NeighborMethod::Exact, h * 1.0001);
    let mut brute = NeighborSearch::new(NeighborMethod::BruteForce, h * 1.0001);
    grid.update(&positions);
    brute.update(&positions);
    assert_eq!(
        neighbor_sets(&grid, &positions),
        neighbor_sets(&brute, &positions)
    );
}

#[test]
fn empty_and_non_finite_inputs() {
    let mut grid = NeighborSearch::new(NeighborMethod::Exact, 0.1);
    assert!(grid.update(&[]));
    assert!(!grid.update(&[Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0)]));
    let mut visited = 0;
    grid.for_each_neighbor(Vec3::ZERO, &[], |_, _, _| visited += 1);
    assert_eq!(visited, 0);
    // Points spread over kilometres do not make a dense grid.
    assert!(!grid.update(&[Vec3::ZERO, Vec3::splat(1.0e4)]));
}

#[test]
fn paper_block_misses_and_extras_are_counted() {
    // A jittered lattice at the paper's spacing and support radius.
    let (s, h) = (0.0271f32, 0.0457f32);
    let mut positions = Vec::new();
    for i in 0..12 {
        for j in 0..12 {
            for k in 0..12 {
                let jitter = ((i * 7 + j * 13 + k * 29) % 17) as f32 / 17.0 - 0.5;
                positions.push(
                    Vec3::new(i as f32, j as f32, k as f32) * s + Vec3::splat(0.1 * s * jitter),
                );
            }
        }
    }
    let mut block = NeighborSearch::new(NeighborMethod::PaperBlock, h);
    assert!(block.update(&positions));
    let stats = compare_with_exact(&block, &positions);
    // Brute-force recount of both figures.
    let voxel = |p: Vec3| (p / (2.0 * h)).floor();
    let (mut missed, mut extra, mut exact) = (0u64, 0u64, 0u64);
    for (i, &a) in positions.iter().enumerate() {
        for (j, &b) in positions.iter().enumerate() {
            if i == j {
                continue;
            }
            let near = (a - b).length_squared() < h * h;
            let same = voxel(a) == voxel(b);
            exact += near as u64;
            missed += (near && !same) as u64;
            extra += (same && !near) as u64;
        }
    }
    assert_eq!(stats.exact_pairs, exact);
    assert_eq!(stats.missed_pairs, missed);
    assert_eq!(stats.extra_pairs, extra);
    assert!(
        missed > 0 && extra > 0,
        "the block method is not exact: {stats:?}"
    );
    let exact_search = {
        let mut e = NeighborSearch::new(NeighborMethod::Exact, h);
        e.update(&positions);
        e
    };
    let none = compare_with_exact(&exact_search, &positions);
    assert_eq!((none.missed_pairs, none.extra_pairs), (0, 0));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn neighbor_list_equals_brute_force(
        pts in prop::collection::vec((-1.0f32..1.0, -1.0f32..1.0, -0.5f32..0.5), 0..2600),
        h in 0.05f32..0.4,
    ) {
        let positions: Vec<Vec3> = pts.into_iter().map(|(x, y, z)| Vec3::new(x, y, z)).collect();
        let mut grid = NeighborSearch::new(NeighborMethod::Exact, h);
        let mut brute = NeighborSearch::new(NeighborMethod::BruteForce, h);
        prop_assert!(grid.update(&positions));
        prop_assert!(brute.update(&positions));
        let mut list = NeighborList::new();
        list.build(&grid, &positions);
        prop_assert_eq!(list.len(), positions.len());
        let expected = neighbor_sets(&brute, &positions);
        let mut pairs = 0;
        for (i, &x) in positions.iter().enumerate() {
            // Same order as the query, same set as brute force.
            let mut visited = Vec::new();
            grid.for_each_neighbor(x, &positions, |j, _, _| visited.push(j as u32));
            prop_assert_eq!(list.neighbors(i), &visited[..]);
            let mut set: Vec<usize> = list.neighbors(i).iter().map(|&j| j as usize).collect();
            set.sort_unstable();
            prop_assert_eq!(&set, &expected[i]);
            pairs += set.len();
        }
        prop_assert_eq!(list.pair_count(), pairs);
    }
}

#[test]
fn neighbor_list_is_reused_and_independent_of_threads() {
    let positions: Vec<Vec3> = (0..5000)
        .map(|i| {
            let f = i as f32;
            Vec3::new(
                (f * 0.618).fract(),
                (f * 0.414).fract(),
                (f * 0.732).fract(),
            )
        })
        .collect();
    let mut grid = NeighborSearch::new(NeighborMethod::Exact, 0.08);
    assert!(grid.update(&positions));
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut list = NeighborList::new();
        pool.install(|| list.build(&grid, &positions));
        (0..positions.len())
            .map(|i| list.neighbors(i).to_vec())
            .collect::<Vec<_>>()
    };
    assert_eq!(build(1), build(3));
    // A second build over fewer particles forgets the first.
    let mut list = NeighborList::new();
    list.build(&grid, &positions);
    let few = &positions[..100];
    assert!(grid.update(few));
    list.build(&grid, few);
    assert_eq!(list.len(), 100);
    let pairs: usize = (0..100).map(|i| list.neighbors(i).len()).sum();
    assert_eq!(list.pair_count(), pairs);
    assert!(list.neighbors(0).contains(&0));
}

#[test]
fn parallel_sort_is_independent_of_threads_and_exact() {
    // Enough points for several sort tasks, in a scrambled order.
    let n = 60_000;
    let positions: Vec<Vec3> = (0..n)
        .map(|i| {
            let f = ((i * 7919) % n) as f32;
            Vec3::new(
                (f * 0.618).fract(),
                (f * 0.414).fract(),
                0.5 * (f * 0.732).fract(),
            )
        })
        .collect();
    let h = 0.03;
    let visits = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut search = NeighborSearch::new(NeighborMethod::Exact, h);
        assert!(pool.install(|| search.update(&positions)));
        let mut list = NeighborList::new();
        pool.install(|| list.build(&search, &positions));
        (0..n)
            .map(|i| list.neighbors(i).to_vec())
            .collect::<Vec<_>>()
    };
    let one = visits(1);
    assert_eq!(one, visits(2));
    assert_eq!(one, visits(4));
    // Against all pairs, for a sample of the particles.
    for i in (0..n).step_by(997) {
        let mut expected: Vec<u32> = (0..n)
            .filter(|&j| (positions[i] - positions[j]).length_squared() < h * h)
            .map(|j| j as u32)
            .collect();
        let mut got = one[i].clone();
        got.sort_unstable();
        expected.sort_unstable();
        assert_eq!(got, expected, "particle {i}");
    }
}

#[test]
fn parallel_sort_of_points_in_cell_order_is_independent_of_threads() {
    // Points in the grid's cell order, as a simulation keeps them, then a few moved
    // across the grid: the sort's tasks skip the blocks of others' cells, and must
    // still find every point of their own.
    let n = 70_000;
    let scrambled: Vec<Vec3> = (0..n)
        .map(|i| {
            let f = ((i * 7919) % n) as f32;
            Vec3::new(
                (f * 0.618).fract(),
                (f * 0.414).fract(),
                (f * 0.732).fract(),
            )
        })
        .collect();
    let h = 0.04;
    let mut grid = UniformGrid::new(0.5 * h);
    assert!(grid.rebuild(&scrambled));
    let mut positions: Vec<Vec3> = grid
        .sorted_indices()
        .iter()
        .map(|&i| scrambled[i as usize])
        .collect();
    for i in (0..n).step_by(4999) {
        positions[i] = Vec3::ONE - positions[i];
    }
    let slots = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut grid = UniformGrid::new(0.5 * h);
        assert!(pool.install(|| grid.rebuild(&positions)));
        grid.sorted_indices().to_vec()
    };
    let one = slots(1);
    assert_eq!(one, slots(2));
    assert_eq!(one, slots(3));
    // The stable sort: by cell (the grid's origin is 0 here), then by index.
    let inv_cell = 1.0 / (0.5 * h);
    let cell = |p: Vec3| {
        let c = (p * inv_cell).floor();
        (c.z as i64, c.y as i64, c.x as i64)
    };
    let mut expected: Vec<u32> = (0..n as u32).collect();
    expected.sort_by_key(|&i| cell(positions[i as usize]));
    assert_eq!(one, expected);
}

#[test]
fn grid_queries_agree_on_coarse_cells() {
    // `for_each_candidate` (27 cells) and `for_each_within` (rows within reach) find the
    // same points within one cell edge.
    let positions: Vec<Vec3> = (0..3000)
        .map(|i| {
            let f = i as f32;
            Vec3::new(
                (f * 0.618).fract(),
                (f * 0.414).fract(),
                (f * 0.732).fract(),
            )
        })
        .collect();
    let mut grid = UniformGrid::new(0.07);
    assert!(grid.rebuild(&positions));
    for &p in positions.iter().step_by(7) {
        let mut a = Vec::new();
        grid.for_each_candidate(p, |j, x| {
            if (x - p).length_squared() < 0.07 * 0.07 {
                a.push(j)
            }
        });
        let mut b = Vec::new();
        grid.for_each_within(p, 0.07, |j, _, _| b.push(j));
        assert_eq!(a, b);
    }
}

#[test]
fn spatial_order_is_a_permutation_in_cell_order() {
    let positions: Vec<Vec3> = (0..2000)
        .map(|i| {
            let f = i as f32;
            Vec3::new(
                (f * 0.618).fract(),
                (f * 0.414).fract(),
                (f * 0.732).fract(),
            )
        })
        .collect();
    let mut search = NeighborSearch::new(NeighborMethod::Exact, 0.1);
    assert!(search.update(&positions));
    let order = search.spatial_order();
    let mut seen = order.to_vec();
    seen.sort_unstable();
    assert_eq!(seen, (0..2000).collect::<Vec<u32>>());
    // Consecutive slots are in non-decreasing (z, y, x) cell order.
    let cell = |p: Vec3| {
        let c = (p / 0.05).floor();
        (c.z as i32, c.y as i32, c.x as i32)
    };
    assert!(
        order
            .windows(2)
            .all(|w| cell(positions[w[0] as usize]) <= cell(positions[w[1] as usize]))
    );
    // Reordered particles have the same neighbour sets, renumbered.
    let reordered: Vec<Vec3> = order.iter().map(|&i| positions[i as usize]).collect();
    let mut again = NeighborSearch::new(NeighborMethod::Exact, 0.1);
    assert!(again.update(&reordered));
    let before = neighbor_sets(&search, &positions);
    let after = neighbor_sets(&again, &reordered);
    for (s, &i) in order.iter().enumerate() {
        let mut renamed: Vec<usize> = after[s].iter().map(|&k| order[k] as usize).collect();
        renamed.sort_unstable();
        assert_eq!(renamed, before[i as usize]);
    }
    assert!(
        NeighborSearch::new(NeighborMethod::BruteForce, 0.1)
            .spatial_order()
            .is_empty()
    );
}

#[test]
fn queries_far_outside_the_grid_find_nothing() {
    let positions = [Vec3::ZERO, Vec3::splat(0.05), Vec3::new(0.3, 0.1, 0.2)];
    let mut search = NeighborSearch::new(NeighborMethod::Exact, 0.1);
    assert!(search.update(&positions));
    for p in [
        Vec3::splat(-0.5),
        Vec3::new(-0.15, 0.0, 0.0),
        Vec3::splat(1.0e12),
        Vec3::splat(-1.0e12),
        Vec3::splat(f32::NAN),
    ] {
        let mut n = 0;
        search.for_each_neighbor(p, &positions, |_, _, _| n += 1);
        assert_eq!(n, 0, "{p:?}");
    }
    // Just outside, within reach, the nearest point is found.
    let mut found = Vec::new();
    search.for_each_neighbor(Vec3::new(-0.09, 0.0, 0.0), &positions, |j, _, _| {
        found.push(j)
    });
    assert_eq!(found, vec![0]);
}

#[test]
fn paper_steps_are_bit_identical_across_thread_counts() {
    // Enough particles for the grid's sort to split into several tasks.
    let text = "name = \"t\"\nduration_s = 1.0\n[vessel]\nshape = \"cube\"\nwidth_m = 0.9\n\
                height_m = 0.9\n[[source]]\nkind = \"block\"\ncenter_m = [0.0, 0.0, 0.4]\n\
                count = 20000\n";
    let scene = crate::scene::Scene::from_toml(text, "<test>", &Default::default()).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = crate::simulation::Simulation::new(scene.clone()).unwrap();
            for _ in 0..3 {
                sim.step(f64::INFINITY).unwrap();
            }
            sim.particles()
                .position
                .iter()
                .chain(&sim.particles().velocity)
                .flat_map(|v| v.to_array().map(f32::to_bits))
                .collect::<Vec<u32>>()
        })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

/// Every method's name reads back as that method; other names as none.
#[test]
fn a_method_is_found_by_its_name() {
    for m in [
        NeighborMethod::Exact,
        NeighborMethod::PaperBlock,
        NeighborMethod::BruteForce,
    ] {
        assert_eq!(NeighborMethod::from_name(m.name()), Some(m));
    }
    assert_eq!(NeighborMethod::from_name("voxels"), None);
}
