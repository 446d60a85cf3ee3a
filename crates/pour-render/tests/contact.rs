//! Liquid meshed against a curved wall, as `pour run` meshes it: seen through the glass,
//! or through the liquid to the glass behind it, it shows as liquid, not as a lattice of
//! dots where the mesh's flat facets stand off the curved wall between vertices that lie
//! on it.

use glam::Vec3;
use pour_render::{Antialiasing, Image, LiquidLook, RenderSettings, render_surface};
use pour_sph::scene::{CameraConfig, Overrides, Scene};
use pour_sph::surface::{SurfaceParams, TriangleMesh, reconstruct_surface};
use pour_sph::vessel::Vessel;

/// Luminance (0–255) of the pixel at `(x, y)`.
fn luminance(img: &Image, x: u32, y: u32) -> f32 {
    let [r, g, b] = img.pixel(x, y).map(f32::from);
    0.2126 * r + 0.7152 * g + 0.0722 * b
}

/// Deep red (as in tests/render.rs).
fn is_wine(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(|c| c as f32);
    r > 25.0 && r > 2.2 * g && r > 1.8 * b
}

/// The vessel of the built-in scene `name` with a third of its depth of liquid at rest,
/// meshed as `pour run` meshes it, and the settings `pour run` renders it with.
fn at_rest(name: &str) -> (Vessel, TriangleMesh, RenderSettings) {
    let scene = Scene::built_in(name, &Overrides::default()).expect("a built-in scene");
    let vessel = scene.vessel().expect("the glass scene's vessel");
    let radius = scene.liquid.params.particle_radius_m();
    let spacing = 2.0 * radius;
    // Particles as the simulation leaves them at rest: a layer half a spacing off the
    // wall, about a spacing apart, and a lattice inside it.
    let top = vessel.inner_bottom_z() + (vessel.rim_z() - vessel.inner_bottom_z()) / 3.0;
    let mut positions: Vec<Vec3> = vessel
        .surface_points(spacing, 0.0)
        .into_iter()
        .filter(|&p| vessel.cavity_sdf(p).abs() < 1e-4)
        .map(|p| p - vessel.cavity_normal(p) * (0.5 * spacing))
        .filter(|p| p.z < top)
        .collect();
    let bounds = vessel.bounds();
    let count = ((bounds.max - bounds.min) / spacing).ceil().as_uvec3();
    for k in 0..count.z {
        for j in 0..count.y {
            for i in 0..count.x {
                let p = bounds.min + (Vec3::new(i as f32, j as f32, k as f32) + 0.5) * spacing;
                if p.z < top && vessel.cavity_sdf(p) <= -1.5 * spacing {
                    positions.push(p);
                }
            }
        }
    }
    assert!(positions.len() > 300, "{} particles", positions.len());
    let params = SurfaceParams::new(radius);
    let solids = scene.build_solids().expect("the scene's solids");
    let states: Vec<_> = solids.iter().map(|s| s.state_at(0.0)).collect();
    let solid = |p: Vec3| pour_sph::simulation::solid_distance(&solids, &states, p);
    let mesh = reconstruct_surface(&positions, &params, Some(&solid)).expect("a surface");
    let settings = RenderSettings {
        camera: scene.camera,
        frame_box_m: Some(scene.subject_bounds()),
        ..RenderSettings::default()
    };
    (vessel, mesh, settings)
}

#[test]
fn liquid_meshed_onto_a_curved_wall_shows_no_dots_through_it() {
    let (vessel, mesh, settings) = at_rest("glass");
    let img = render_surface(&vessel, &LiquidLook::red_wine(), Some(&mesh), &settings);
    // The lowest 30 % of the rows with wine: the liquid seen through the wall it lies
    // on, below the crest of its free surface.
    let rows: Vec<u32> = (0..img.height)
        .filter(|&y| (0..img.width).any(|x| is_wine(img.pixel(x, y))))
        .collect();
    let (first, last) = (rows[0], rows[rows.len() - 1]);
    let from = last - (0.3 * (last - first) as f32) as u32;
    // A dot: a wine pixel darker by more than 6 levels than the mean of the eight
    // around it, all wine too (so not an edge of the liquid).
    let (mut wine, mut dots) = (0usize, 0usize);
    for y in from..last {
        for x in 1..img.width - 1 {
            let around: Vec<(u32, u32)> = (0..9)
                .filter(|&k| k != 4)
                .map(|k| (x + k % 3 - 1, y + k / 3 - 1))
                .collect();
            if !is_wine(img.pixel(x, y)) || !around.iter().all(|&(u, v)| is_wine(img.pixel(u, v))) {
                continue;
            }
            wine += 1;
            let mean = around
                .iter()
                .map(|&(u, v)| luminance(&img, u, v))
                .sum::<f32>()
                / 8.0;
            if luminance(&img, x, y) < mean - 6.0 {
                dots += 1;
            }
        }
    }
    let share = dots as f64 / wine as f64;
    println!(
        "{dots} dots among {wine} wine pixels ({:.2} %)",
        100.0 * share
    );
    assert!(wine > 3000, "{wine} wine pixels");
    // Measured: none of 8042; 112 of 5895 (1.9 %) when such liquid was taken for a
    // surface of its own behind the glass, reflecting the sky where facets stand off
    // the wall and not where vertices touch it.
    assert!(share < 0.002, "{dots} dots among {wine} wine pixels");
}

/// Adaptive sampling (one sample where the picture is flat, up to five at edges) draws
/// what four samples in every pixel draw.
#[test]
fn adaptive_sampling_draws_what_full_sampling_draws() {
    let (vessel, mesh, settings) = at_rest("glass");
    let look = LiquidLook::red_wine();
    let draw = |antialiasing| {
        let settings = RenderSettings {
            antialiasing,
            ..settings
        };
        render_surface(&vessel, &look, Some(&mesh), &settings)
    };
    let (adaptive, full) = (draw(Antialiasing::Adaptive), draw(Antialiasing::Full));
    let levels: Vec<u8> = adaptive
        .rgb
        .iter()
        .zip(&full.rgb)
        .map(|(a, b)| a.abs_diff(*b))
        .collect();
    let mean = levels.iter().map(|&d| f64::from(d)).sum::<f64>() / levels.len() as f64;
    let far = levels
        .chunks(3)
        .filter(|p| p.iter().any(|&d| d > 32))
        .count();
    let share = far as f64 / (levels.len() / 3) as f64;
    println!(
        "mean {mean:.3} levels; {far} pixels ({:.3} %) over 32",
        100.0 * share
    );
    // Measured: 0.176 levels, 46 pixels (0.007 %).
    assert!(mean < 0.3, "mean difference {mean} levels");
    assert!(share < 0.0005, "{far} pixels differ by over 32 levels");
}

/// Water in the bowl, its floor seen through the water's surface: where the
/// ray leaves the water for the glass it meets no air between them, so the glass
/// reflects no sky there (it did where the water's facets stood off the bowl: a lattice
/// of bright cells).
#[test]
fn the_glass_behind_water_on_a_curved_wall_shows_no_dots() {
    let (vessel, mesh, settings) = at_rest("bowl");
    let bounds = vessel.bounds();
    let centre = Vec3::new(
        0.5 * (bounds.min.x + bounds.max.x),
        0.5 * (bounds.min.y + bounds.max.y),
        vessel.inner_bottom_z(),
    );
    // The floor appears lifted through the water's surface, seen obliquely.
    let depth = mesh.vertices.iter().fold(f32::MIN, |m, v| m.max(v.z)) - centre.z;
    let settings = RenderSettings {
        camera: CameraConfig {
            position_m: Some(settings.camera_for(&vessel).eye_m),
            target_m: Some(centre + Vec3::Z * (0.6 * depth)),
            fov_deg: Some(6.0),
            width_px: Some(240),
            height_px: Some(240),
        },
        ..settings
    };
    let img = render_surface(&vessel, &LiquidLook::water(), Some(&mesh), &settings);
    // A cell's edge: a pixel more than 4 levels off the mean of the eight around it, in
    // the floor under the middle of the water (rows 100–150, columns 60–180 of 240:
    // above them the water's far side, below them its near side against the glass).
    let (mut seen, mut edges) = (0usize, 0usize);
    for y in 100..150 {
        for x in 60..180 {
            let mean = (0..9)
                .filter(|&k| k != 4)
                .map(|k| luminance(&img, x + k % 3 - 1, y + k / 3 - 1))
                .sum::<f32>()
                / 8.0;
            seen += 1;
            if (luminance(&img, x, y) - mean).abs() > 4.0 {
                edges += 1;
            }
        }
    }
    let share = edges as f64 / seen as f64;
    println!(
        "{edges} of {seen} pixels ({:.1} %) stand out",
        100.0 * share
    );
    // Measured: 5 of 6000 (0.08 %); 525 (8.75 %) with air between the water and the
    // glass where the water's facets stood off the bowl.
    assert!(share < 0.01, "{edges} of {seen} pixels stand out");
}
