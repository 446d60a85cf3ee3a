//! Times frames of the glass with red wine at rest (mesh refined to about 55 000
//! triangles, as a reconstructed 2 000-particle surface may have):
//! `RAYON_NUM_THREADS=2 cargo run --release -p pour-render --example bench`.
//! `POUR_BENCH_FRAMES=1` renders one frame (for `valgrind --tool=callgrind`);
//! `POUR_BENCH_OUT=file.png` writes the last frame.

use glam::Vec3;
use pour_render::{Antialiasing, LiquidLook, RenderSettings, render_surface, rest::liquid_at_rest};
use pour_sph::surface::TriangleMesh;
use pour_sph::vessel::{Vessel, VesselShape};

/// Splits every triangle into four at its edge midpoints.
fn refine(m: &TriangleMesh) -> TriangleMesh {
    let mut out = TriangleMesh {
        vertices: m.vertices.clone(),
        normals: m.normals.clone(),
        triangles: Vec::new(),
    };
    for t in &m.triangles {
        let [a, b, c] = *t;
        let mut mid = |i: u32, j: u32| {
            let (p, q) = (m.vertices[i as usize], m.vertices[j as usize]);
            let n = (m.normals[i as usize] + m.normals[j as usize]).normalize_or_zero();
            out.vertices.push(0.5 * (p + q));
            out.normals.push(n);
            (out.vertices.len() - 1) as u32
        };
        let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
        out.triangles
            .extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    out
}

fn main() {
    let vessel = Vessel {
        shape: VesselShape::Glass {
            radius_m: 0.25,
            height_m: 0.6,
        },
        position_m: Vec3::ZERO,
        wall_thickness_m: 0.03,
    };
    let mesh = refine(&liquid_at_rest(&vessel, 0.45 * vessel.capacity()));
    let aa = match std::env::args().nth(1).as_deref() {
        Some("off") => Antialiasing::Off,
        Some("full") => Antialiasing::Full,
        _ => Antialiasing::Adaptive,
    };
    let settings = RenderSettings {
        antialiasing: aa,
        ..RenderSettings::default()
    };
    let frames = std::env::var("POUR_BENCH_FRAMES")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(7)
        .max(1);
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..frames {
        let start = std::time::Instant::now();
        let image = render_surface(&vessel, &LiquidLook::red_wine(), Some(&mesh), &settings);
        times.push(start.elapsed().as_secs_f64());
        last = Some(std::hint::black_box(image));
    }
    if let (Ok(path), Some(image)) = (std::env::var("POUR_BENCH_OUT"), last) {
        image.write_png(path).expect("write the frame");
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{} triangles, {}x{}, {} threads: median {:.3} s (min {:.3}, max {:.3})",
        mesh.triangles.len(),
        960,
        720,
        rayon::current_num_threads(),
        times[times.len() / 2],
        times[0],
        times[times.len() - 1]
    );
}
