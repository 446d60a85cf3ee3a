//! Surface reconstruction: pour's `reconstruct_surface` against `splashsurf_lib` on the
//! same particles, at the same particle radius, support radius and cell size, run
//! alternately so both see the same machine state.

use crate::cases::liquid_block;
use crate::stats::{median, timed};
use pour_sph::surface::{SurfaceParams, TriangleMesh, reconstruct_surface};
use splashsurf_lib::nalgebra::Vector3;

/// Options of `pour-bench surface`.
#[derive(clap::Args)]
pub struct SurfaceArgs {
    /// Particle counts to run (approximate: the cube root is rounded).
    #[arg(long, value_delimiter = ',', default_values_t = [10_000, 100_000, 1_000_000])]
    pub sizes: Vec<usize>,
    /// Timed repetitions per library and size (after one warm-up run each).
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Particle spacing (m); the particle radius is half of it.
    #[arg(long, default_value_t = 0.025)]
    pub spacing: f32,
}

struct Case {
    particles: usize,
    pour_s: Vec<f64>,
    splash_s: Vec<f64>,
    pour_mesh: TriangleMesh,
    splash_mesh: TriangleMesh,
}

/// Runs the comparison and prints a table and one JSON line per size.
pub fn run(args: &SurfaceArgs) -> anyhow::Result<()> {
    let r = 0.5 * args.spacing;
    let params = SurfaceParams::new(r);
    println!(
        "surface reconstruction, particle radius {r} m, support {} m, cell {} m, {} threads, \
         {} repetitions",
        params.support_radius_m,
        params.cell_size_m,
        rayon::current_num_threads(),
        args.reps
    );
    let mut cases = Vec::new();
    for &n in &args.sizes {
        let positions = liquid_block(n, args.spacing);
        let splash_positions: Vec<Vector3<f32>> = positions
            .iter()
            .map(|p| Vector3::new(p.x, p.y, p.z))
            .collect();
        let splash_params =
            splashsurf_lib::Parameters::new(r, params.support_radius_m, params.cell_size_m);
        let pour_once = || reconstruct_surface(&positions, &params, None);
        let splash_once =
            || splashsurf_lib::reconstruct_surface::<i64, f32>(&splash_positions, &splash_params);
        let mut pour_mesh = pour_once()?;
        let splash_mesh = to_mesh(&splash_once()?.mesh);
        let (mut pour_s, mut splash_s) = (Vec::new(), Vec::new());
        for _ in 0..args.reps {
            let (m, t) = timed(pour_once);
            pour_mesh = m?;
            pour_s.push(t);
            let (m, t) = timed(splash_once);
            m?;
            splash_s.push(t);
        }
        cases.push(Case {
            particles: positions.len(),
            pour_s,
            splash_s,
            pour_mesh,
            splash_mesh,
        });
    }
    print_table(&cases, args.spacing);
    Ok(())
}

fn to_mesh(m: &splashsurf_lib::mesh::TriMesh3d<f32>) -> TriangleMesh {
    let mut mesh = TriangleMesh {
        vertices: m
            .vertices
            .iter()
            .map(|v| glam::Vec3::new(v.x, v.y, v.z))
            .collect(),
        normals: Vec::new(),
        triangles: m.triangles.iter().map(|t| t.map(|i| i as u32)).collect(),
    };
    mesh.compute_normals();
    mesh
}

fn print_table(cases: &[Case], spacing: f32) {
    println!();
    println!(
        "| particles | pour median (s) | splashsurf median (s) | pour / splashsurf | pour triangles | splashsurf triangles | pour volume error | splashsurf volume error | pour open edges | splashsurf open edges |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut json = Vec::new();
    for c in cases {
        let (tp, ts) = (median(&c.pour_s), median(&c.splash_s));
        let particle_volume = c.particles as f64 * (spacing as f64).powi(3);
        let err = |m: &TriangleMesh| m.volume() / particle_volume - 1.0;
        let (dp, ds) = (c.pour_mesh.edge_defects(), c.splash_mesh.edge_defects());
        println!(
            "| {} | {tp:.4} | {ts:.4} | {:.3} | {} | {} | {:+.2} % | {:+.2} % | {} | {} |",
            c.particles,
            tp / ts,
            c.pour_mesh.triangles.len(),
            c.splash_mesh.triangles.len(),
            100.0 * err(&c.pour_mesh),
            100.0 * err(&c.splash_mesh),
            dp.boundary + dp.non_manifold,
            ds.boundary + ds.non_manifold,
        );
        json.push(serde_json::json!({
            "bench": "surface",
            "particles": c.particles,
            "pour_median_s": tp,
            "splashsurf_median_s": ts,
            "ratio_pour_over_splashsurf": tp / ts,
            "pour_triangles": c.pour_mesh.triangles.len(),
            "splashsurf_triangles": c.splash_mesh.triangles.len(),
            "pour_volume_error": err(&c.pour_mesh),
            "splashsurf_volume_error": err(&c.splash_mesh),
            "pour_times_s": c.pour_s,
            "splashsurf_times_s": c.splash_s,
        }));
    }
    println!();
    for line in json {
        println!("{line}");
    }
}
