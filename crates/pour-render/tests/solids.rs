//! Frames of solids drawn from meshes: a vessel from its wall mesh looks as the former
//! analytic walls drew it, several posed solids (one tilted) all show, an opaque solid
//! shows its colour and casts a shadow, bad meshes do not break a frame, and frames do
//! not depend on the number of threads.

use glam::{Quat, Vec3};
use pour_render::solids::{DEFAULT_CREASE_DEG, crease_normals};
use pour_render::{
    Antialiasing, Camera, Image, LiquidLook, ParticleStyle, RenderSettings, SolidSurface,
    render_particles_solids, render_surface, render_surface_solids, rest::liquid_at_rest,
};
use pour_sph::math::Aabb;
use pour_sph::scene::CameraConfig;
use pour_sph::solid::Pose;
use pour_sph::surface::TriangleMesh;
use pour_sph::vessel::{Vessel, VesselShape};
use std::borrow::Cow;

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn small(aa: Antialiasing, frame_box_m: Option<Aabb>) -> RenderSettings {
    RenderSettings {
        camera: CameraConfig {
            width_px: Some(240),
            height_px: Some(180),
            ..Default::default()
        },
        antialiasing: aa,
        frame_box_m,
    }
}

/// Mean absolute difference per channel (0–255), and the share of pixels whose
/// largest channel difference exceeds `big`.
fn difference(a: &Image, b: &Image, big: u8) -> (f64, f64) {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let sum: u64 = a
        .rgb
        .iter()
        .zip(&b.rgb)
        .map(|(x, y)| x.abs_diff(*y) as u64)
        .sum();
    let far = a
        .rgb
        .chunks(3)
        .zip(b.rgb.chunks(3))
        .filter(|(p, q)| p.iter().zip(*q).any(|(x, y)| x.abs_diff(*y) > big))
        .count();
    (
        sum as f64 / a.rgb.len() as f64,
        far as f64 / (a.rgb.len() / 3) as f64,
    )
}

/// `solid` turned by `rotation` about `pivot`, then moved so that `pivot` is at `to`.
fn posed(
    solid: SolidSurface<'static>,
    rotation: Quat,
    pivot: Vec3,
    to: Vec3,
) -> SolidSurface<'static> {
    solid.posed(Pose {
        position_m: to - rotation * pivot,
        orientation: rotation,
    })
}

/// The pixels (inside the picture) that `mesh`'s vertices project to.
fn projected_pixels(cam: &Camera, mesh: &TriangleMesh) -> Vec<(u32, u32)> {
    let mut px: Vec<(u32, u32)> = mesh
        .vertices
        .iter()
        .filter_map(|&p| cam.project(p))
        .filter(|&(x, y, _)| x >= 0.0 && y >= 0.0)
        .map(|(x, y, _)| (x as u32, y as u32))
        .filter(|&(x, y)| x < cam.width_px && y < cam.height_px)
        .collect();
    px.sort_unstable();
    px.dedup();
    px
}

/// The share of `pixels` where the two pictures differ by more than `by` in a channel.
fn share_differing(a: &Image, b: &Image, pixels: &[(u32, u32)], by: u8) -> f64 {
    let n = pixels
        .iter()
        .filter(|&&(x, y)| {
            let (p, q) = (a.pixel(x, y), b.pixel(x, y));
            (0..3).any(|c| p[c].abs_diff(q[c]) > by)
        })
        .count();
    n as f64 / pixels.len().max(1) as f64
}

/// A closed box of 12 triangles on 8 shared vertices, outward.
fn cuboid(min: Vec3, max: Vec3) -> TriangleMesh {
    let corner = |i: u32| {
        Vec3::new(
            if i & 1 == 0 { min.x } else { max.x },
            if i & 2 == 0 { min.y } else { max.y },
            if i & 4 == 0 { min.z } else { max.z },
        )
    };
    let mut mesh = TriangleMesh {
        vertices: (0..8).map(corner).collect(),
        normals: Vec::new(),
        triangles: vec![
            [0, 2, 3],
            [0, 3, 1],
            [4, 5, 7],
            [4, 7, 6],
            [0, 1, 5],
            [0, 5, 4],
            [2, 6, 7],
            [2, 7, 3],
            [0, 4, 6],
            [0, 6, 2],
            [1, 3, 7],
            [1, 7, 5],
        ],
    };
    assert!(mesh.volume() > 0.0, "outward");
    mesh.compute_normals();
    mesh
}

/// The reference pictures were rendered with the former analytic walls (exact
/// ray–wall intervals) at the same settings, before the renderer took meshes. A vessel
/// is drawn from its exact shape again, and from its wall mesh alone it looks the same.
#[test]
fn a_vessel_exact_or_from_its_wall_mesh_looks_as_the_analytic_walls_drew_it() -> TestResult {
    let settings = small(Antialiasing::Adaptive, None);
    let cases = [
        (
            "glass",
            VesselShape::Glass {
                radius_m: 0.25,
                height_m: 0.6,
            },
            LiquidLook::red_wine(),
        ),
        (
            "bowl",
            VesselShape::Bowl { radius_m: 0.3 },
            LiquidLook::water(),
        ),
        (
            "cube",
            VesselShape::Cube {
                width_m: 0.5,
                height_m: 0.4,
            },
            LiquidLook::water(),
        ),
        (
            "trapezoid",
            VesselShape::Trapezoid {
                bottom_width_m: 0.3,
                top_width_m: 0.5,
                height_m: 0.4,
            },
            LiquidLook::red_wine(),
        ),
    ];
    for (name, shape, look) in cases {
        let v = Vessel {
            shape,
            position_m: Vec3::new(0.1, -0.05, 0.0),
            wall_thickness_m: 0.03,
        };
        let mesh = liquid_at_rest(&v, 0.45 * v.capacity());
        let path = format!(
            "{}/tests/data/analytic-{name}.png",
            env!("CARGO_MANIFEST_DIR")
        );
        let reference = Image::read_png(path)?;
        let exact = render_surface(&v, &look, Some(&mesh), &settings);
        // The same wall as a mesh only, in the same frame.
        let wall = SolidSurface::glass(SolidSurface::from_vessel(&v).mesh);
        let framed = small(Antialiasing::Adaptive, Some(v.bounds()));
        assert_eq!(
            framed.camera_for_solids(std::slice::from_ref(&wall)),
            settings.camera_for(&v)
        );
        let meshed =
            render_surface_solids(&[wall], v.outer_bottom_z(), &look, Some(&mesh), &framed);
        // Different pictures: the samples kept from an earlier frame are not taken for
        // a wall drawn otherwise.
        assert_ne!(exact.rgb, meshed.rgb, "{name}: exact and mesh drawn alike");
        for (how, image, mean_limit) in [("exact", &exact, 0.1), ("mesh", &meshed, 0.4)] {
            let (mean, far) = difference(image, &reference, 24);
            println!(
                "{name}, {how}: mean |Δ| {mean:.3} levels, {:.3} % of pixels off by > 24",
                100.0 * far
            );
            // Measured: exact 0.04–0.05 levels and at most 0.02 % of the pixels; mesh
            // 0.04–0.13 levels, at most 0.05 % (edges of reflected lights, which the
            // wall's facets move by a pixel).
            assert!(mean < mean_limit, "{name}, {how}: mean difference {mean}");
            assert!(
                far < 0.005,
                "{name}, {how}: {far} of the pixels differ much"
            );
        }
    }
    Ok(())
}

#[test]
fn two_solids_one_tilted_sixty_degrees_both_show() {
    let glass = Vessel {
        shape: VesselShape::Glass {
            radius_m: 0.12,
            height_m: 0.3,
        },
        position_m: Vec3::new(-0.2, 0.0, 0.0),
        wall_thickness_m: 0.012,
    };
    let bottle = Vessel {
        shape: VesselShape::Glass {
            radius_m: 0.07,
            height_m: 0.26,
        },
        position_m: Vec3::ZERO,
        wall_thickness_m: 0.01,
    };
    // Turned 60° about the horizontal x axis about its middle, held up beside the
    // glass: its mouth points sideways and down.
    let tilted = posed(
        SolidSurface::from_vessel(&bottle),
        Quat::from_rotation_x(60f32.to_radians()),
        Vec3::new(0.0, 0.0, 0.14),
        Vec3::new(0.2, 0.05, 0.35),
    );
    let solids = vec![SolidSurface::from_vessel(&glass), tilted];
    // The same camera with and without the solids: it frames a box holding both.
    let frame = pour_render::solids::bounds_of(&solids).padded(0.05);
    let settings = small(Antialiasing::Off, Some(frame));
    let look = LiquidLook::water();
    let floor_only = render_surface_solids(&[], 0.0, &look, None, &settings);
    let image = render_surface_solids(&solids, 0.0, &look, None, &settings);
    let cam = settings.camera_for_solids(&solids);
    assert_eq!(cam, settings.camera_for_solids(&[]));
    for (name, solid) in ["glass", "tilted bottle"].iter().zip(&solids) {
        let pixels = projected_pixels(&cam, &solid.mesh);
        assert!(pixels.len() > 100, "{name} is in the picture");
        let share = share_differing(&image, &floor_only, &pixels, 6);
        println!(
            "{name}: {:.0} % of its pixels differ from the floor",
            100.0 * share
        );
        assert!(share > 0.6, "{name}: only {share} of its pixels show it");
    }
}

#[test]
fn an_opaque_solid_shows_its_colour_and_casts_a_shadow() {
    let blue = [0.04, 0.09, 0.55];
    let block = crease_normals(
        &cuboid(Vec3::new(-0.15, -0.1, 0.0), Vec3::new(0.15, 0.1, 0.2)),
        DEFAULT_CREASE_DEG,
    );
    // Split at every edge: each corner of the box gets its three faces' normals.
    assert_eq!(block.vertices.len(), 24);
    let solids = [SolidSurface::opaque(Cow::Borrowed(&block), blue)];
    let frame = pour_render::solids::bounds_of(&solids).padded(0.3);
    let settings = small(Antialiasing::Adaptive, Some(frame));
    let look = LiquidLook::water();
    let floor_only = render_surface_solids(&[], 0.0, &look, None, &settings);
    let image = render_surface_solids(&solids, 0.0, &look, None, &settings);
    let cam = settings.camera_for_solids(&solids);
    let is_blue = |[r, g, b]: [u8; 3]| b as f32 > 1.6 * r as f32 && b as f32 > 1.3 * g as f32;
    let pixels = projected_pixels(&cam, &block);
    let (x0, y0) = pixels
        .iter()
        .fold((u32::MAX, u32::MAX), |(a, b), p| (a.min(p.0), b.min(p.1)));
    let (x1, y1) = pixels
        .iter()
        .fold((0, 0), |(a, b), p| (a.max(p.0), b.max(p.1)));
    let inside: Vec<[u8; 3]> = (y0..=y1)
        .flat_map(|y| (x0..=x1).map(move |x| (x, y)))
        .map(|(x, y)| image.pixel(x, y))
        .collect();
    let share = inside.iter().filter(|p| is_blue(**p)).count() as f64 / inside.len() as f64;
    assert!(share > 0.5, "{share} of the block's box is blue");
    assert_eq!(
        (0..floor_only.height)
            .flat_map(|y| (0..floor_only.width).map(move |x| (x, y)))
            .filter(|&(x, y)| is_blue(floor_only.pixel(x, y)))
            .count(),
        0,
        "nothing else is blue"
    );
    // Beside it, the floor in its shadow is darker than the bare floor (the light is
    // high: the shadow is short, 124 pixels measured).
    let shadow = (0..image.height)
        .flat_map(|y| (0..image.width).map(move |x| (x, y)))
        .filter(|&(x, y)| !(x0..=x1).contains(&x) || !(y0..=y1).contains(&y))
        .filter(|&(x, y)| {
            let (p, q) = (image.pixel(x, y), floor_only.pixel(x, y));
            (p[0] as i32) + 12 < q[0] as i32
        })
        .count();
    assert!(shadow > 60, "{shadow} shadowed floor pixels");
}

#[test]
fn bad_solid_meshes_do_not_break_a_frame() {
    let settings = small(Antialiasing::Full, None);
    let glass = Vessel {
        shape: VesselShape::Glass {
            radius_m: 0.1,
            height_m: 0.2,
        },
        position_m: Vec3::ZERO,
        wall_thickness_m: 0.01,
    };
    let mut broken = glass.wall_mesh(32);
    broken.vertices[3] = Vec3::NAN;
    broken.normals.truncate(5);
    broken.triangles.push([0, 1, u32::MAX]);
    let mut open = cuboid(Vec3::splat(0.2), Vec3::splat(0.3));
    open.triangles.truncate(9);
    let empty = TriangleMesh::default();
    let solids = [
        SolidSurface::glass(Cow::Borrowed(&broken)),
        SolidSurface::glass(Cow::Borrowed(&open)),
        SolidSurface::opaque(Cow::Borrowed(&empty), [f32::NAN, 2.0, -1.0]),
    ];
    let look = LiquidLook::red_wine();
    for floor in [0.0, f32::NAN, f32::INFINITY] {
        let image = render_surface_solids(&solids, floor, &look, None, &settings);
        assert_eq!(image.rgb.len(), 240 * 180 * 3);
    }
    let none = render_surface_solids(&[], 0.0, &look, None, &settings);
    assert_eq!(none.rgb.len(), 240 * 180 * 3);
    let style = ParticleStyle {
        values: &[1.0, 2.0],
        label: "speed",
        range: None,
        radius_m: None,
    };
    let positions = [Vec3::new(0.0, 0.0, 0.1), Vec3::NAN];
    render_particles_solids(&[], f32::NAN, &positions, &style, &settings);
    render_particles_solids(&solids, 0.0, &positions, &style, &settings);
}

#[test]
fn frames_of_solids_do_not_depend_on_the_thread_count() -> TestResult {
    let glass = Vessel {
        shape: VesselShape::Glass {
            radius_m: 0.12,
            height_m: 0.3,
        },
        position_m: Vec3::ZERO,
        wall_thickness_m: 0.012,
    };
    let tilted = posed(
        SolidSurface::from_vessel(&glass),
        Quat::from_rotation_y(-70f32.to_radians()),
        Vec3::new(0.0, 0.0, 0.15),
        Vec3::new(0.25, 0.0, 0.45),
    );
    let block = cuboid(Vec3::new(-0.4, -0.1, 0.0), Vec3::new(-0.25, 0.1, 0.12));
    let solids = vec![
        SolidSurface::from_vessel(&glass),
        tilted,
        SolidSurface::opaque(Cow::Borrowed(&block), [0.5, 0.3, 0.1]),
    ];
    let wine = liquid_at_rest(&glass, 0.4 * glass.capacity());
    let settings = small(Antialiasing::Adaptive, None);
    let positions: Vec<Vec3> = (0..200)
        .map(|i| {
            Vec3::new(
                (i % 10) as f32 * 0.015 - 0.07,
                (i / 10 % 5) as f32 * 0.015,
                0.05,
            )
        })
        .collect();
    let values: Vec<f32> = (0..200).map(|i| i as f32).collect();
    let style = ParticleStyle {
        values: &values,
        label: "speed (m/s)",
        range: None,
        radius_m: None,
    };
    let render = |threads: usize| -> Result<(Vec<u8>, Vec<u8>), Box<dyn std::error::Error>> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        let (surface, particles) = pool.install(|| {
            let surface = render_surface_solids(
                &solids,
                0.0,
                &LiquidLook::red_wine(),
                Some(&wine),
                &settings,
            );
            let particles = render_particles_solids(&solids, 0.0, &positions, &style, &settings);
            (surface, particles)
        });
        Ok((surface.png_bytes()?, particles.png_bytes()?))
    };
    let one = render(1)?;
    assert_eq!(one, render(2)?);
    assert_eq!(one, render(3)?);
    Ok(())
}
