//! Times the surface view of frames of a `pour run` output folder, meshed and framed as
//! `pour run` does for the built-in `glass` scene:
//! `cargo run --release -p pour-render --example run_frames -- RUN_DIR [FRAME...]`
//! (default frames 40 80 120). `POUR_BENCH_OUT=DIR` writes the pictures there;
//! `POUR_SCENE=bowl` takes another built-in scene of one vessel.

use pour_render::{LiquidLook, RenderSettings, render_surface};
use pour_sph::io::frame::read_particle_frame;
use pour_sph::scene::{Overrides, Scene};
use pour_sph::surface::{SurfaceParams, reconstruct_surface};

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().expect("a run folder"));
    let mut frames: Vec<usize> = args.map(|a| a.parse().expect("a frame number")).collect();
    if frames.is_empty() {
        frames = vec![40, 80, 120];
    }
    let name = std::env::var("POUR_SCENE").unwrap_or_else(|_| "glass".into());
    let scene = Scene::built_in(&name, &Overrides::default()).expect("a built-in scene");
    // The scene's liquid as `pour run` draws it (a custom colour as water).
    let look = match scene.liquid.colour_name.as_str() {
        "red-wine" => LiquidLook::red_wine(),
        _ => LiquidLook::water(),
    };
    let vessel = scene.vessel().expect("a scene of one vessel");
    let settings = RenderSettings {
        camera: scene.camera,
        frame_box_m: Some(scene.subject_bounds()),
        ..RenderSettings::default()
    };
    let params = SurfaceParams::new(scene.liquid.params.particle_radius_m());
    let solids = scene.build_solids().expect("the scene's solids");
    let states: Vec<_> = solids.iter().map(|s| s.state_at(0.0)).collect();
    let solid = |p: glam::Vec3| pour_sph::simulation::solid_distance(&solids, &states, p);
    let mut total = 0.0;
    for f in frames {
        let path = dir.join(format!("particles/frame_{f:05}.ply"));
        let particles = read_particle_frame(&path).expect("a particle frame");
        let mesh =
            reconstruct_surface(&particles.position, &params, Some(&solid)).expect("a surface");
        let start = std::time::Instant::now();
        let image = render_surface(&vessel, &look, Some(&mesh), &settings);
        let s = start.elapsed().as_secs_f64();
        total += s;
        println!("frame {f}: {} triangles, {s:.3} s", mesh.triangles.len());
        if let Ok(out) = std::env::var("POUR_BENCH_OUT") {
            image
                .write_png(std::path::Path::new(&out).join(format!("frame_{f:05}.png")))
                .expect("write the frame");
        }
    }
    println!("render total {total:.3} s");
}
