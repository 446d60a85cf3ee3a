use super::*;

fn vessels() -> Vec<Vessel> {
    let at = Vec3::new(0.1, -0.2, 0.05);
    [
        VesselShape::Glass {
            radius_m: 0.25,
            height_m: 0.6,
        },
        VesselShape::Bowl { radius_m: 0.35 },
        VesselShape::Cube {
            width_m: 0.5,
            height_m: 0.5,
        },
        VesselShape::Trapezoid {
            bottom_width_m: 0.3,
            top_width_m: 0.7,
            height_m: 0.45,
        },
    ]
    .into_iter()
    .map(|shape| Vessel {
        shape,
        position_m: at,
        wall_thickness_m: 0.03,
    })
    .collect()
}

#[test]
fn lining_lies_inside_the_wall_with_normals_out_of_it() {
    for v in vessels() {
        let lining = v.lining(0.015, 0.015 * 0.999);
        assert!(
            lining.len() > 100,
            "{}: {} fixed particles",
            v.shape.name(),
            lining.len()
        );
        for f in &lining {
            assert!(
                v.in_wall(f.position) || v.wall_sdf(f.position) < 1e-4,
                "{}: fixed particle at {:?} is not in the wall (sdf {})",
                v.shape.name(),
                f.position,
                v.wall_sdf(f.position)
            );
            // A step along the normal leaves the wall.
            let out = f.position + f.normal * 0.03;
            assert!(
                !v.in_wall(out),
                "{}: normal {:?} at {:?} points into the wall",
                v.shape.name(),
                f.normal,
                f.position
            );
            assert!((f.normal.length() - 1.0).abs() < 1e-4);
        }
    }
}

#[test]
fn inner_lining_is_even() {
    // Nearest-neighbour distances among inner fixed particles stay near the spacing.
    for v in vessels() {
        let s = 0.02;
        let lining: Vec<_> = v
            .lining(s, 0.01)
            .into_iter()
            .filter(|f| v.cavity_sdf(f.position) < 0.015)
            .collect();
        let mut worst: f32 = 0.0;
        for (i, a) in lining.iter().enumerate() {
            let nearest = lining
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, b)| a.position.distance(b.position))
                .fold(f32::INFINITY, f32::min);
            assert!(
                nearest > 0.2 * s,
                "{}: two fixed particles {nearest} m apart",
                v.shape.name()
            );
            worst = worst.max(nearest);
        }
        assert!(
            worst < 1.8 * s,
            "{}: a gap of {worst} m in the lining",
            v.shape.name()
        );
    }
}

#[test]
fn sdf_signs_and_normals() {
    for v in vessels() {
        let c = Vec3::new(v.position_m.x, v.position_m.y, v.inner_bottom_z() + 0.05);
        assert!(v.cavity_sdf(c) < 0.0 && v.holds(c), "{}", v.shape.name());
        let below = Vec3::new(c.x, c.y, v.outer_bottom_z() - 0.01);
        assert!(v.cavity_sdf(below) > v.wall_thickness_m);
        let in_wall = Vec3::new(c.x, c.y, v.inner_bottom_z() - 0.5 * v.wall_thickness_m);
        assert!(v.in_wall(in_wall) && v.wall_sdf(in_wall) < 0.0);
        assert!(v.cavity_normal(in_wall).dot(-Vec3::Z) > 0.99);
        let above = Vec3::new(c.x, c.y, v.rim_z() + 0.1);
        assert!(!v.holds(above) && !v.in_wall(above));
    }
}

#[test]
fn volume_below_matches_monte_carlo() {
    for v in vessels() {
        let b = v.bounds();
        let z = v.inner_bottom_z() + 0.7 * v.shape.inner_depth();
        let n = 200_000u32;
        let mut inside = 0u32;
        // A fixed low-discrepancy sequence keeps the test deterministic.
        for i in 0..n {
            let f = |k: f64| ((i as f64 + 0.5) * k).fract() as f32;
            let p =
                b.min + b.size() * Vec3::new(f(0.819_172_513), f(0.671_043_607), f(0.549_700_478));
            if v.holds(p) && p.z <= z {
                inside += 1;
            }
        }
        let size = b.size();
        let mc = inside as f64 / n as f64 * (size.x * size.y * size.z) as f64;
        let exact = v.volume_below(z);
        assert!(
            (mc - exact).abs() / exact < 0.01,
            "{}: {mc} vs {exact}",
            v.shape.name()
        );
        let h = v.fill_height(exact);
        assert!((h - z).abs() < 1e-4);
    }
}
