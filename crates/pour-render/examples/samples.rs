//! Writes sample pictures of each vessel with red wine or water at rest:
//! `cargo run --release -p pour-render --example samples -- OUT_DIR`.

use glam::Vec3;
use pour_render::{
    LiquidLook, ParticleStyle, RenderSettings, render_particles, render_surface,
    rest::liquid_at_rest,
};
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
    Ok(())
}
