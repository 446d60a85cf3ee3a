//! Writes sample pictures of each vessel with red wine or water at rest, the particle
//! view, and several solids (a tilted glass above another, an opaque block):
//! `cargo run --release -p pour-render --example samples -- OUT_DIR`.

use glam::{Quat, Vec3};
use pour_render::{
    LiquidLook, ParticleStyle, RenderSettings, SolidMaterial, SolidSurface, Stage,
    render_particles, render_surface, render_surface_solids, rest::liquid_at_rest,
};
use pour_sph::solid::Pose;
use pour_sph::vessel::{Vessel, VesselShape};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "samples".into()));
    std::fs::create_dir_all(&out)?;
    let settings = RenderSettings::default();
    let cases = [
        (
            "glass",
            VesselShape::Glass {
                radius_m: 0.25,
                height_m: 0.6,
            },
            LiquidLook::red_wine(),
            0.45,
        ),
        (
            "bowl",
            VesselShape::Bowl { radius_m: 0.3 },
            LiquidLook::water(),
            0.6,
        ),
        (
            "cube",
            VesselShape::Cube {
                width_m: 0.5,
                height_m: 0.4,
            },
            LiquidLook::water(),
            0.5,
        ),
        (
            "trapezoid",
            VesselShape::Trapezoid {
                bottom_width_m: 0.3,
                top_width_m: 0.5,
                height_m: 0.4,
            },
            LiquidLook::red_wine(),
            0.5,
        ),
    ];
    for (name, shape, look, fraction) in cases {
        let vessel = Vessel {
            shape,
            position_m: Vec3::ZERO,
            wall_thickness_m: 0.03,
        };
        let mesh = liquid_at_rest(&vessel, fraction * vessel.capacity());
        let start = std::time::Instant::now();
        let image = render_surface(&vessel, &look, Some(&mesh), &settings);
        println!(
            "{name}: {} triangles, {:.3} s",
            mesh.triangles.len(),
            start.elapsed().as_secs_f64()
        );
        image.write_png(out.join(format!("{name}.png")))?;
        let wine = render_surface(&vessel, &LiquidLook::red_wine(), Some(&mesh), &settings);
        wine.write_png(out.join(format!("{name}-wine.png")))?;
        let empty = render_surface(&vessel, &look, None, &settings);
        empty.write_png(out.join(format!("{name}-empty.png")))?;
    }
    // The particle view of a small block of "liquid" in the glass.
    let vessel = Vessel {
        shape: VesselShape::Glass {
            radius_m: 0.25,
            height_m: 0.6,
        },
        position_m: Vec3::ZERO,
        wall_thickness_m: 0.03,
    };
    let mut positions = Vec::new();
    let mut speeds = Vec::new();
    for i in 0..2000 {
        let (x, y, z) = (i % 12, (i / 12) % 12, i / 144);
        let p =
            Vec3::new(x as f32 - 5.5, y as f32 - 5.5, z as f32) * 0.03 + Vec3::new(0.0, 0.0, 0.1);
        if vessel.holds(p) {
            positions.push(p);
            speeds.push(p.z * 2.0);
        }
    }
    let style = ParticleStyle {
        values: &speeds,
        label: "speed (m/s)",
        range: None,
        radius_m: None,
    };
    render_particles(&vessel, &positions, &style, &settings)
        .write_png(out.join("particles.png"))?;
    // A glass of wine, a second glass tilted 60° over it, and an opaque block.
    let glass = Vessel {
        shape: VesselShape::Glass {
            radius_m: 0.12,
            height_m: 0.3,
        },
        position_m: Vec3::ZERO,
        wall_thickness_m: 0.012,
    };
    let turn = Quat::from_rotation_y(-60f32.to_radians());
    let tilted = SolidSurface::from_vessel(&glass).posed(Pose {
        position_m: Vec3::new(0.22, 0.0, 0.42) - turn * Vec3::new(0.0, 0.0, 0.15),
        orientation: turn,
    });
    let block = SolidSurface {
        material: SolidMaterial::Opaque {
            colour_linear_rgb: [0.05, 0.12, 0.5],
        },
        ..SolidSurface::from_vessel(&Vessel {
            shape: VesselShape::Cube {
                width_m: 0.16,
                height_m: 0.1,
            },
            position_m: Vec3::new(-0.25, 0.2, 0.0),
            wall_thickness_m: 0.08,
        })
    };
    let stage = Stage::new(vec![SolidSurface::from_vessel(&glass), tilted, block]);
    let wine = liquid_at_rest(&glass, 0.4 * glass.capacity());
    let start = std::time::Instant::now();
    let image = render_surface_solids(
        &stage.solids,
        stage.floor_z_m,
        &LiquidLook::red_wine(),
        Some(&wine),
        &settings,
    );
    println!(
        "solids: {} triangles, {:.3} s",
        stage
            .solids
            .iter()
            .map(|s| s.mesh.triangles.len())
            .sum::<usize>(),
        start.elapsed().as_secs_f64()
    );
    image.write_png(out.join("solids.png"))?;
    Ok(())
}
