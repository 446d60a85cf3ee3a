//! Rendered frames: liquid where it should be and nowhere else, empty vessels, the
//! particle view, robustness to bad input, and determinism across thread counts.

use glam::Vec3;
use pour_render::{
    Antialiasing, Camera, Image, LiquidLook, ParticleStyle, RenderSettings, render_particles,
    render_surface, rest::liquid_at_rest,
};
use pour_sph::scene::CameraConfig;
use pour_sph::surface::TriangleMesh;
use pour_sph::vessel::{Vessel, VesselShape};

fn vessels() -> Vec<Vessel> {
    [
        VesselShape::Glass {
            radius_m: 0.25,
            height_m: 0.6,
        },
        VesselShape::Bowl { radius_m: 0.3 },
        VesselShape::Cube {
            width_m: 0.5,
            height_m: 0.4,
        },
        VesselShape::Trapezoid {
            bottom_width_m: 0.3,
            top_width_m: 0.5,
            height_m: 0.4,
        },
    ]
    .into_iter()
    .map(|shape| Vessel {
        shape,
        position_m: Vec3::new(0.1, -0.05, 0.0),
        wall_thickness_m: 0.03,
    })
    .collect()
}

fn small(aa: Antialiasing) -> RenderSettings {
    RenderSettings {
        camera: CameraConfig {
            width_px: Some(240),
            height_px: Some(180),
            ..Default::default()
        },
        antialiasing: aa,
        frame_box_m: None,
    }
}

/// Deep red: what red wine looks like and nothing else in the scene does (the floor,
/// the glass and the wine's pink shadow are all far less saturated).
fn is_wine(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(|c| c as f32);
    r > 25.0 && r > 2.2 * g && r > 1.8 * b
}

fn pixels(img: &Image) -> impl Iterator<Item = (u32, u32, [u8; 3])> + '_ {
    (0..img.height).flat_map(move |y| (0..img.width).map(move |x| (x, y, img.pixel(x, y))))
}

/// The projected bounding rectangle (x0, y0, x1, y1) of points.
fn projected_rect(cam: &Camera, points: impl IntoIterator<Item = Vec3>) -> (f32, f32, f32, f32) {
    points.into_iter().fold(
        (f32::MAX, f32::MAX, f32::MIN, f32::MIN),
        |(a, b, c, d), p| {
            let (x, y, _) = cam.project(p).expect("in front of the camera");
            (a.min(x), b.min(y), c.max(x), d.max(y))
        },
    )
}

fn box_corners(v: &Vessel) -> Vec<Vec3> {
    let b = v.bounds();
    (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            )
        })
        .collect()
}

#[test]
fn liquid_at_rest_is_inside_the_vessel_and_below_its_level() {
    let settings = small(Antialiasing::Adaptive);
    for v in vessels() {
        let volume = 0.45 * v.capacity();
        let level = v.fill_height(volume);
        let mesh = liquid_at_rest(&v, volume);
        let img = render_surface(&v, &LiquidLook::red_wine(), Some(&mesh), &settings);
        let cam = settings.camera_for(&v);
        let (x0, y0, x1, y1) = projected_rect(&cam, box_corners(&v));
        // The highest point of the liquid's top in the picture: its far edge.
        let e = v.outer_half_extent();
        let ring = (0..64).map(|k| {
            let a = k as f32 / 64.0 * std::f32::consts::TAU;
            Vec3::new(
                v.position_m.x + e * a.cos(),
                v.position_m.y + e * a.sin(),
                level,
            )
        });
        let (_, level_y, _, _) = projected_rect(&cam, ring);
        let wine: Vec<(u32, u32)> = pixels(&img)
            .filter(|p| is_wine(p.2))
            .map(|(x, y, _)| (x, y))
            .collect();
        assert!(
            wine.len() > 200,
            "{:?}: only {} wine pixels",
            v.shape,
            wine.len()
        );
        for &(x, y) in &wine {
            let (x, y) = (x as f32 + 0.5, y as f32 + 0.5);
            assert!(
                x >= x0 - 1.0 && x <= x1 + 1.0 && y >= y0 - 1.0 && y <= y1 + 1.0,
                "{:?}: wine outside the vessel at {x},{y}",
                v.shape
            );
            assert!(
                y >= level_y - 1.0,
                "{:?}: wine above the level at {x},{y} (level row {level_y})",
                v.shape
            );
        }
        // The liquid seen through the front wall, a little inside it, is wine.
        let z = v.inner_bottom_z() + 0.4 * (level - v.inner_bottom_z());
        let to_eye = Vec3::new(
            cam.eye_m.x - v.position_m.x,
            cam.eye_m.y - v.position_m.y,
            0.0,
        );
        // Straight towards the nearest face of a box, so as to look through one face.
        let towards = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y]
            .into_iter()
            .max_by(|a, b| a.dot(to_eye).total_cmp(&b.dot(to_eye)))
            .unwrap();
        let mut front = Vec3::new(v.position_m.x, v.position_m.y, z);
        while v.cavity_sdf(front + towards * 0.01) < -0.03 {
            front += towards * 0.01;
        }
        let (cx, cy, _) = cam.project(front).unwrap();
        // Around it (a reflected light may cross the point itself) most pixels are wine.
        let window: Vec<[u8; 3]> = (-6..=6)
            .flat_map(|dy| (-6..=6).map(move |dx| (cx as i64 + dx, cy as i64 + dy)))
            .map(|(x, y)| img.pixel(x as u32, y as u32))
            .collect();
        let share = window.iter().filter(|p| is_wine(**p)).count() as f32 / window.len() as f32;
        assert!(
            share > 0.5,
            "{:?}: {share} of the pixels at the front are wine",
            v.shape
        );
    }
}

#[test]
fn a_liquid_of_any_colour_shows_in_that_colour() {
    let settings = small(Antialiasing::Off);
    let v = vessels()[1];
    let mesh = liquid_at_rest(&v, 0.6 * v.capacity());
    let img = render_surface(
        &v,
        &LiquidLook::from_rgb([20, 160, 30]),
        Some(&mesh),
        &settings,
    );
    let green = pixels(&img)
        .filter(|(_, _, [r, g, b])| *g as f32 > 1.6 * *r as f32 && *g as f32 > 1.6 * *b as f32)
        .count();
    assert!(green > 500, "{green}");
}

#[test]
fn an_empty_frame_shows_vessel_and_floor_only() {
    let settings = small(Antialiasing::Adaptive);
    for v in vessels() {
        let empty = TriangleMesh::default();
        for img in [
            render_surface(&v, &LiquidLook::red_wine(), None, &settings),
            render_surface(&v, &LiquidLook::red_wine(), Some(&empty), &settings),
        ] {
            assert_eq!(
                pixels(&img).filter(|p| is_wine(p.2)).count(),
                0,
                "{:?}",
                v.shape
            );
            let cam = settings.camera_for(&v);
            let (x0, y0, x1, y1) = projected_rect(&cam, box_corners(&v));
            let inside = |x: u32, y: u32| {
                (x as f32) >= x0 && (x as f32) <= x1 && (y as f32) >= y0 && (y as f32) <= y1
            };
            // The glass shows as highlights (rim, reflected lights) inside its outline;
            // the floor alone never gets that bright.
            let lightness = |p: [u8; 3]| *p.iter().min().unwrap_or(&0);
            let floor_max = pixels(&img)
                .filter(|&(x, y, _)| !inside(x, y))
                .map(|(_, _, p)| lightness(p))
                .max()
                .unwrap_or(0);
            let glints = pixels(&img)
                .filter(|&(x, y, p)| inside(x, y) && lightness(p) > floor_max.saturating_add(15))
                .count();
            assert!(
                glints > 20,
                "{:?}: {glints} highlight pixels brighter than the floor's {floor_max}",
                v.shape
            );
            // The floor is a neutral grey.
            for (x, y) in [(2, img.height - 3), (img.width - 3, img.height - 3), (2, 2)] {
                let [r, g, b] = img.pixel(x, y);
                assert!(
                    (40..220).contains(&r) && r.abs_diff(g) < 12 && r.abs_diff(b) < 16,
                    "floor at {x},{y}: {r},{g},{b}"
                );
            }
        }
    }
}

#[test]
fn frames_are_deterministic_across_thread_counts() {
    let settings = small(Antialiasing::Adaptive);
    let v = vessels()[0];
    let mesh = liquid_at_rest(&v, 0.4 * v.capacity());
    let render = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            render_surface(&v, &LiquidLook::red_wine(), Some(&mesh), &settings)
                .png_bytes()
                .unwrap()
        })
    };
    let one = render(1);
    assert_eq!(one, render(2));
    assert_eq!(one, render(2));
    assert_eq!(one, render(3));
}

#[test]
fn bad_input_does_not_panic() {
    let settings = small(Antialiasing::Full);
    let v = vessels()[0];
    let mut mesh = liquid_at_rest(&v, 0.3 * v.capacity());
    mesh.vertices[5] = Vec3::NAN;
    mesh.normals.truncate(10);
    mesh.triangles.push([0, 1, u32::MAX]);
    let img = render_surface(&v, &LiquidLook::water(), Some(&mesh), &settings);
    assert_eq!(img.rgb.len(), 240 * 180 * 3);
    let style = ParticleStyle {
        values: &[],
        label: "",
        range: Some((f32::NAN, 1.0)),
        radius_m: Some(-1.0),
    };
    render_particles(&v, &[], &style, &settings);
    let positions = [Vec3::NAN, Vec3::new(0.1, 0.0, 0.2), Vec3::INFINITY];
    let style = ParticleStyle {
        values: &[1.0],
        label: "speed",
        range: None,
        radius_m: None,
    };
    render_particles(&v, &positions, &style, &settings);
    let cam = RenderSettings {
        camera: CameraConfig {
            position_m: Some(Vec3::new(0.1, -0.05, 0.3)),
            ..settings.camera
        },
        ..settings
    };
    render_surface(&v, &LiquidLook::red_wine(), Some(&mesh), &cam);
}

#[test]
fn particle_view_colours_particles_and_draws_a_legend() {
    let settings = small(Antialiasing::Off);
    let v = vessels()[0];
    let positions: Vec<Vec3> = (0..400)
        .map(|i| {
            Vec3::new(
                (i % 8) as f32 * 0.04 - 0.14 + 0.1,
                ((i / 8) % 8) as f32 * 0.04 - 0.14 - 0.05,
                0.1 + (i / 64) as f32 * 0.04,
            )
        })
        .collect();
    let values: Vec<f32> = positions.iter().map(|p| p.z).collect();
    let style = ParticleStyle {
        values: &values,
        label: "speed (m/s)",
        range: None,
        radius_m: None,
    };
    let img = render_particles(&v, &positions, &style, &settings);
    // Viridis' ends: purple at the bottom, yellow at the top.
    let yellow = pixels(&img)
        .filter(|(_, _, [r, g, b])| *r > 150 && *g > 150 && *b < 90)
        .count();
    let purple = pixels(&img)
        .filter(|(_, _, [r, g, b])| *b > g.saturating_add(25) && *r > g.saturating_add(10))
        .count();
    assert!(yellow > 50 && purple > 50, "{yellow} {purple}");
    // The legend panel in the top-right corner is light with dark text.
    let legend: Vec<[u8; 3]> = (5..60)
        .flat_map(|y| (170..235).map(move |x| (x, y)))
        .map(|(x, y)| img.pixel(x, y))
        .collect();
    assert!(legend.iter().filter(|p| p.iter().all(|&c| c > 235)).count() > 400);
    assert!(legend.iter().filter(|p| p.iter().all(|&c| c < 60)).count() > 20);
}

/// Liquid against a wall is meshed onto the wall's surface, within rounding on either
/// side of it. Pushed 0.02 mm into the glass, the wine at rest in each vessel still shows
/// as wine through the wall, as it does a millimetre inside: a ray meets the liquid's
/// surface inside the glass and goes on in the liquid (it used to leave the glass past
/// that surface and take the liquid's far side for its near one, drawing the sky there:
/// 0 % of the glass's wine pixels stayed wine; 97.7–99.7 % now).
#[test]
fn liquid_touching_the_wall_shows_through_it() {
    let settings = small(Antialiasing::Off);
    for v in vessels() {
        let inside = liquid_at_rest(&v, 0.45 * v.capacity());
        let mut touching = inside.clone();
        // Every vertex but the flat top's, moved along its normal through the 1 mm gap
        // the mesh leaves, to 0.02 mm into the wall.
        for (p, n) in touching.vertices.iter_mut().zip(&touching.normals) {
            if n.z < 0.99 {
                *p += *n * 1.02e-3;
            }
        }
        let look = LiquidLook::red_wine();
        let a = render_surface(&v, &look, Some(&inside), &settings);
        let b = render_surface(&v, &look, Some(&touching), &settings);
        let wine: Vec<usize> = pixels(&a)
            .enumerate()
            .filter(|(_, (_, _, p))| is_wine(*p))
            .map(|(k, _)| k)
            .collect();
        assert!(
            wine.len() > 200,
            "{:?}: {} wine pixels",
            v.shape,
            wine.len()
        );
        let still = wine
            .iter()
            .filter(|&&k| is_wine(b.rgb[3 * k..3 * k + 3].try_into().unwrap()))
            .count();
        let share = still as f64 / wine.len() as f64;
        println!(
            "{:?}: {:.1} % of {} wine pixels",
            v.shape,
            100.0 * share,
            wine.len()
        );
        assert!(share > 0.97, "{:?}: only {share} still wine", v.shape);
    }
}
