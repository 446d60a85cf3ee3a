//! Every reconstructed surface is a closed edge-manifold: each edge is shared by exactly
//! two triangles that run along it in opposite directions, no triangle has zero area and
//! no two vertices share a position. Checked on every frame of short real runs (with the
//! vessel's wall, as `pour run` meshes them) and on random particle sets.

use pour_sph::math::Vec3;
use pour_sph::preset::Preset;
use pour_sph::scene::{Overrides, Scene};
use pour_sph::simulation::Simulation;
use pour_sph::surface::{Obstacle, SurfaceParams, TriangleMesh, reconstruct_surface};
use proptest::prelude::*;

/// What keeps `mesh` from being a closed edge-manifold with distinct vertices and
/// triangles of non-zero area, one line per kind of defect (empty if none). `cell_m` sets
/// the scale below which a triangle counts as having zero area.
fn closure_defects(mesh: &TriangleMesh, cell_m: f32) -> Vec<String> {
    let mut out = Vec::new();
    let n = mesh.vertices.len() as u32;
    if let Some(t) = mesh.triangles.iter().find(|t| t.iter().any(|&i| i >= n)) {
        out.push(format!("triangle {t:?} indexes past {n} vertices"));
        return out;
    }
    // Directed edges: each must occur once, and its reverse once.
    let mut directed: Vec<(u32, u32)> = mesh
        .triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .collect();
    directed.sort_unstable();
    let repeated = directed.windows(2).filter(|w| w[0] == w[1]).count();
    let unpaired = directed
        .iter()
        .filter(|&&(a, b)| directed.binary_search(&(b, a)).is_err())
        .count();
    let mut undirected: Vec<(u32, u32)> = directed
        .iter()
        .map(|&(a, b)| (a.min(b), a.max(b)))
        .collect();
    undirected.sort_unstable();
    let mut shared_by_more = 0;
    let mut i = 0;
    while i < undirected.len() {
        let j = i + undirected[i..].partition_point(|e| *e == undirected[i]);
        shared_by_more += usize::from(j - i > 2);
        i = j;
    }
    if repeated + unpaired + shared_by_more > 0 {
        out.push(format!(
            "{unpaired} directed edges without a reverse twin, {repeated} directed edges used \
             twice, {shared_by_more} edges shared by more than two triangles"
        ));
    }
    // Zero area: a repeated corner, or a cross product negligible at the cell's scale.
    let tiny = 1e-9 * f64::from(cell_m).powi(2);
    let degenerate: Vec<_> = mesh
        .triangles
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize].as_dvec3());
            t[0] == t[1] || t[1] == t[2] || t[2] == t[0] || (b - a).cross(c - a).length() <= tiny
        })
        .collect();
    if let Some(t) = degenerate.first() {
        out.push(format!(
            "{} triangles of zero area, e.g. {t:?} at {:?}",
            degenerate.len(),
            t.map(|i| mesh.vertices[i as usize])
        ));
    }
    // Duplicate positions (-0 and +0 count as the same).
    let mut positions: Vec<[u32; 3]> = mesh
        .vertices
        .iter()
        .map(|v| v.to_array().map(|x| (x + 0.0).to_bits()))
        .collect();
    positions.sort_unstable();
    let duplicates = positions.windows(2).filter(|w| w[0] == w[1]).count();
    if duplicates > 0 {
        out.push(format!("{duplicates} duplicate vertex positions"));
    }
    out
}

/// Runs built-in scene `name` with `preset` for `duration_s` at `fps`, meshes every frame
/// as `pour run` does (with the vessel's wall and floor as obstacle) and returns the
/// defects of each frame that has any, with the number of frames.
fn run_frames(
    name: &str,
    preset: Preset,
    duration_s: f64,
    fps: f64,
) -> (Vec<(usize, Vec<String>)>, usize) {
    let overrides = Overrides {
        duration_s: Some(duration_s),
        fps: Some(fps),
        preset: Some(preset),
        ..Overrides::default()
    };
    let scene = Scene::built_in(name, &overrides).expect("built-in scene");
    let params = SurfaceParams::new(scene.liquid.params.particle_radius_m());
    let mut sim = Simulation::new(scene.clone()).expect("valid scene");
    let frames = (duration_s * fps).round() as usize;
    let mut bad = Vec::new();
    let mut meshed = 0;
    for frame in 0..=frames {
        sim.advance_to(frame as f64 / fps).expect("simulation step");
        let solid = |p: Vec3| sim.solid_distance(p);
        let mesh = reconstruct_surface(&sim.particles().position, &params, Some(&solid))
            .expect("valid particles");
        meshed += usize::from(!mesh.is_empty());
        let defects = closure_defects(&mesh, params.cell_size_m);
        if !defects.is_empty() {
            bad.push((frame, defects));
        }
    }
    assert!(
        meshed > frames / 2,
        "{name}: only {meshed} frames have a surface"
    );
    (bad, frames + 1)
}

fn assert_every_frame_closed(name: &str, preset: Preset, duration_s: f64, fps: f64) {
    let (bad, frames) = run_frames(name, preset, duration_s, fps);
    eprintln!(
        "{name} ({preset:?}): {} of {frames} frames not closed",
        bad.len()
    );
    assert!(
        bad.is_empty(),
        "{name} ({preset:?}): {} of {frames} frames not closed: {bad:#?}",
        bad.len()
    );
}

#[test]
fn glass_paper_run_every_frame_closed() {
    assert_every_frame_closed("glass", Preset::Paper, 2.0, 10.0);
}

#[test]
fn glass_water_run_every_frame_closed() {
    assert_every_frame_closed("glass", Preset::Water, 1.0, 10.0);
}

#[test]
fn cube_water_run_every_frame_closed() {
    assert_every_frame_closed("cube", Preset::Water, 1.0, 10.0);
}

#[test]
fn bowl_and_trapezoid_paper_runs_every_frame_closed() {
    assert_every_frame_closed("bowl", Preset::Paper, 1.5, 10.0);
    assert_every_frame_closed("trapezoid", Preset::Paper, 1.5, 10.0);
}

#[test]
fn wine_and_wcsph_runs_every_frame_closed() {
    assert_every_frame_closed("bowl", Preset::Wine, 0.8, 10.0);
    assert_every_frame_closed("trapezoid", Preset::WaterWcsph, 0.5, 10.0);
}

/// The checker itself: a tetrahedron passes; a hole, a doubled triangle pair, a
/// duplicate vertex and a flat triangle are each caught.
#[test]
fn checker_catches_each_defect() {
    let v = vec![
        Vec3::ZERO,
        Vec3::X,
        Vec3::Y,
        Vec3::Z,
        Vec3::new(0.5, 0.5, 0.0),
    ];
    let closed = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
    let mesh = |vertices: &[Vec3], triangles: &[[u32; 3]]| TriangleMesh {
        vertices: vertices.to_vec(),
        normals: Vec::new(),
        triangles: triangles.to_vec(),
    };
    assert!(closure_defects(&mesh(&v[..4], &closed), 1.0).is_empty());
    assert!(!closure_defects(&mesh(&v[..4], &closed[..3]), 1.0).is_empty());
    let mut doubled = closed.clone();
    doubled.extend([[0, 1, 3], [0, 3, 1]]);
    assert!(!closure_defects(&mesh(&v[..4], &doubled), 1.0).is_empty());
    let mut dup = v[..4].to_vec();
    dup.push(Vec3::Z);
    assert!(!closure_defects(&mesh(&dup, &closed), 1.0).is_empty());
    // Vertex 4 on edge 1–2 of the base: the split base has one flat triangle.
    let split = [
        [0, 2, 4],
        [0, 4, 1],
        [1, 4, 2],
        [0, 1, 3],
        [1, 2, 3],
        [2, 0, 3],
    ];
    let flat = closure_defects(&mesh(&v, &split), 1.0);
    assert!(flat.iter().any(|d| d.contains("zero area")), "{flat:?}");
}

/// A grid-aligned solid for the property test: nothing, a floor at grid height
/// `floor_cells`, or also a wall at `x = wall_cells` cells (distance exactly 0 on grid
/// points, the case that put vertices on grid points).
fn obstacle_distance(
    kind: u8,
    cell: f32,
    floor_cells: i32,
    wall_cells: i32,
) -> impl Fn(Vec3) -> f32 {
    let floor = floor_cells as f32 * cell;
    let wall = wall_cells as f32 * cell;
    move |p: Vec3| match kind {
        1 => p.z - floor,
        _ => (p.z - floor).min(wall - p.x),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Random clouds of 1 to 160 particles, loose enough to make thin sheets, tunnels and
    /// saddles, anywhere relative to the blocks (both signs), at several iso values, with
    /// and without a grid-aligned floor and wall cutting through them.
    #[test]
    fn random_particle_sets_give_closed_meshes(
        points in prop::collection::vec((0.0f32..1.0, 0.0f32..1.0, 0.0f32..1.0), 1..160),
        origin in (-40i32..40, -40i32..40, -40i32..40),
        side_cells in 4.0f32..40.0,
        radius in prop::sample::select(vec![0.01f32, 0.0125, 0.02]),
        iso in prop::sample::select(vec![0.2f32, 0.5, SurfaceParams::DEFAULT_ISO_VALUE, 0.9]),
        obstacle in 0u8..3,
        floor_frac in 0.0f32..0.7,
        wall_frac in 0.3f32..1.0,
    ) {
        let params = SurfaceParams { iso_value: iso, ..SurfaceParams::new(radius) };
        let c = params.cell_size_m;
        let o = Vec3::new(origin.0 as f32, origin.1 as f32, origin.2 as f32) * c;
        let side = side_cells * c;
        let positions: Vec<Vec3> = points
            .iter()
            .map(|&(x, y, z)| o + Vec3::new(x, y, z) * side)
            .collect();
        let floor_cells = origin.2 + (floor_frac * side_cells) as i32;
        let wall_cells = origin.0 + (wall_frac * side_cells) as i32;
        let distance = obstacle_distance(obstacle, c, floor_cells, wall_cells);
        let solid: Option<Obstacle<'_>> = (obstacle > 0).then_some(&distance as Obstacle<'_>);
        let mesh = reconstruct_surface(&positions, &params, solid).expect("valid particles");
        let defects = closure_defects(&mesh, c);
        prop_assert!(defects.is_empty(), "{} triangles: {:?}", mesh.triangles.len(), defects);
    }
}
