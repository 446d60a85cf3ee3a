use super::*;
use crate::preset::PaperParams;

fn load(text: &str) -> crate::Result<Scene> {
    Scene::from_toml(text, "test.toml", &Overrides::default())
}

const MINIMAL: &str = r#"
[vessel]
shape = "cube"
width_m = 0.5
[[source]]
kind = "block"
center_m = [0.0, 0.0, 0.9]
"#;

#[test]
fn built_in_scenes_load() {
    for name in crate::scene::PAPER_SCENES {
        let s = Scene::built_in(name, &Overrides::default()).unwrap();
        assert_eq!(s.name, name);
        assert_eq!(s.particle_count(), 2000);
        assert_eq!(s.vessel().unwrap().shape.name(), name);
    }
}

#[test]
fn defaults_are_filled_in() {
    let s = load(MINIMAL).unwrap();
    assert_eq!(s.duration_s, 5.0);
    assert_eq!(s.fps, 25.0);
    assert_eq!(s.particle_count(), 2000);
    assert_eq!(s.liquid.params, LiquidModel::Paper(PaperParams::default()));
    assert_eq!(
        s.vessel().unwrap().shape,
        crate::vessel::VesselShape::Cube {
            width_m: 0.5,
            height_m: 0.5
        }
    );
}

#[test]
fn overrides_apply_and_are_checked() {
    let o = Overrides {
        particles: Some(500),
        duration_s: Some(1.0),
        ..Default::default()
    };
    let s = Scene::from_toml(MINIMAL, "t", &o).unwrap();
    assert_eq!((s.particle_count(), s.duration_s), (500, 1.0));
    let zero = Overrides {
        particles: Some(0),
        ..Default::default()
    };
    let e = Scene::from_toml(MINIMAL, "t", &zero)
        .unwrap_err()
        .to_string();
    assert!(e.contains("--particles") && e.contains("zero"), "{e}");
    // Shared so that a source gets none: refused as the override, not as that source.
    let two = format!(
        "{MINIMAL}\n[[source]]\nkind = \"block\"\ncount = 100\ncenter_m = [0.0, 0.0, 0.3]\n"
    );
    let one = Overrides {
        particles: Some(1),
        ..Default::default()
    };
    let e = Scene::from_toml(&two, "t", &one).unwrap_err().to_string();
    assert!(
        e.contains("--particles") && e.contains("leaves source[1] with none"),
        "{e}"
    );
    // The total it asks for is one that works (2000 and 100: about 21, not 2).
    let enough: usize = e
        .rsplit("at least ")
        .next()
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("{e}"));
    assert!(enough > 2, "{e}");
    let at = |n| Overrides {
        particles: Some(n),
        ..Default::default()
    };
    assert!(Scene::from_toml(&two, "t", &at(enough)).is_ok(), "{e}");
    assert!(Scene::from_toml(&two, "t", &at(enough - 1)).is_err(), "{e}");
}

fn expect_error(text: &str, field: &str) {
    match load(text) {
        Ok(_) => panic!("accepted a scene with a bad `{field}`"),
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.contains("test.toml") && msg.contains(field),
                "`{field}` not named in: {msg}"
            );
        }
    }
}

#[test]
fn bad_values_name_their_field() {
    expect_error(
        &MINIMAL.replace("width_m = 0.5", "width_m = -0.5"),
        "vessel.width_m",
    );
    expect_error(
        &MINIMAL.replace("width_m = 0.5", "width_m = 0.01"),
        "vessel.width_m",
    );
    expect_error(&MINIMAL.replace("\"cube\"", "\"vase\""), "vessel.shape");
    expect_error(&format!("{MINIMAL}\ncount = 0"), "source[0].count");
    expect_error(&format!("duration_s = -1.0\n{MINIMAL}"), "duration_s");
    expect_error(&format!("time_step_s = 0.05\n{MINIMAL}"), "time_step_s");
    expect_error(&format!("fps = 0\n{MINIMAL}"), "fps");
    expect_error(
        &format!("{MINIMAL}\n[liquid.params]\nsupport_radius_m = 0.001"),
        "liquid.params.support_radius_m",
    );
    expect_error(&MINIMAL.replace("0.9]", "0.03]"), "source[0].center_m");
    expect_error(
        &format!("{MINIMAL}\n[liquid]\ncolour = \"blue\""),
        "liquid.colour",
    );
    expect_error(
        "[[source]]\nkind = \"block\"\ncenter_m = [0.0, 0.0, 1.0]",
        "vessel",
    );
    expect_error("[vessel]\nshape = \"cube\"\nwidth_m = 0.5", "source");
}

#[test]
fn values_found_in_review_are_refused() {
    expect_error(&format!("name = \"../elsewhere\"\n{MINIMAL}"), "name");
    expect_error(&format!("name = \"\"\n{MINIMAL}"), "name");
    expect_error(
        &format!("{MINIMAL}\n[camera]\nwidth_px = 100000"),
        "camera.width_px",
    );
    expect_error(
        &format!("{MINIMAL}\n[camera]\nfov_deg = nan"),
        "camera.fov_deg",
    );
    expect_error(&format!("duration_s = 0.01\n{MINIMAL}"), "duration_s");
    expect_error(
        &format!("{MINIMAL}\ncount = 9223372036854775807"),
        "source[0].count",
    );
    expect_error(
        &MINIMAL.replace(
            "width_m = 0.5",
            "width_m = 0.5\nfixed_particle_spacing_m = 0.0001",
        ),
        "vessel.fixed_particle_spacing_m",
    );
    let trapezoid = "[vessel]\nshape = \"trapezoid\"\nbottom_width_m = 0.6\ntop_width_m = 0.1\nheight_m = 0.3\n[[source]]\nkind = \"block\"\ncenter_m = [0.0, 0.0, 0.9]\ncount = 10\n";
    expect_error(trapezoid, "vessel.top_width_m");
    // A nozzle whose disc reaches into the wall, though its centre is clear.
    let wide = "[vessel]\nshape = \"cube\"\nwidth_m = 0.4\n[[source]]\nkind = \"stream\"\nposition_m = [0.0, 0.0, 0.3]\nspeed_m_s = 1.0\nradius_m = 0.5\n";
    expect_error(wide, "source[0].position_m");
    // Frames end at the last whole frame.
    let s = load(&format!("duration_s = 0.3\n{MINIMAL}")).unwrap();
    assert_eq!(s.frame_count(), 7);
}

/// Found in review: a second source of no particles beside one with particles, and
/// numbers past the end of a fixed-length list, were taken without a word.
#[test]
fn zero_sources_and_overlong_lists_are_refused() {
    let second =
        format!("{MINIMAL}\n[[source]]\nkind = \"block\"\ncenter_m = [0.0, 0.0, 0.5]\ncount = 0\n");
    expect_error(&second, "source[1].count");
    let solid = |extra: &str| {
        format!(
            "[[solid]]\nname = \"cup\"\nshape = \"cube\"\nwidth_m = 0.3\nheight_m = 0.2\n{extra}\n[[source]]\nkind = \"block\"\ncenter_m = [0.0, 0.0, 0.1]\ncount = 100\n"
        )
    };
    assert!(load(&solid("axis_angle_deg = [0.0, 0.0, 1.0, 30.0]")).is_ok());
    for (extra, field) in [
        (
            "axis_angle_deg = [0.0, 0.0, 1.0, 30.0, 99.0]",
            "axis_angle_deg",
        ),
        ("axis_angle_deg = [0.0, 0.0, 30.0]", "axis_angle_deg"),
        (
            "[solid.motion]\nkind = \"tilt\"\npivot_m = [0.0, 0.0, 0.0]\naxis = [0.0, 1.0, 0.0]\nangles_deg = [[0.0, 0.0, 999.0], [1.0, 30.0]]",
            "angles_deg",
        ),
        (
            "[solid.motion]\nkind = \"keyframes\"\n[[solid.motion.keys]]\ntime_s = 0.0\naxis_angle_deg = [0.0, 0.0, 1.0, 0.0, 5.0]",
            "axis_angle_deg",
        ),
    ] {
        let e = load(&solid(extra)).unwrap_err().to_string();
        assert!(
            e.contains("test.toml") && e.contains(field) && e.contains("exactly"),
            "{extra}: {e}"
        );
    }
}

/// Found in review: a mesh that cannot be read named neither the scene nor the field,
/// and a fill of less than a particle was rounded up to one (20 000 times the request).
#[test]
fn mesh_read_errors_and_tiny_fills_name_the_scene_and_field() {
    let mesh = "[[solid]]\nname = \"cup\"\nshape = \"mesh\"\nfile = \"/nonexistent/cup.obj\"\n[[source]]\nkind = \"block\"\ncenter_m = [0.0, 0.0, 0.5]\ncount = 10\n";
    let e = load(mesh).unwrap_err().to_string();
    assert!(
        e.contains("test.toml") && e.contains("solid[0].file") && e.contains("cup.obj"),
        "{e}"
    );
    let fill = |amount: &str| {
        format!(
            "[[solid]]\nname = \"box\"\nshape = \"cube\"\nwidth_m = 0.5\n[[source]]\nkind = \"fill\"\nsolid = \"box\"\n{amount}\n"
        )
    };
    expect_error(&fill("volume_ml = 0.001"), "source[0].volume_ml");
    expect_error(&fill("volume_m3 = 1e-9"), "source[0].volume_m3");
    expect_error(&fill("level_m = 0.001"), "source[0].level_m");
    assert!(load(&fill("volume_ml = 500")).is_ok());
    // The field written is the one named (max_iterations = 0 was reported against
    // min_divergence_iterations, which the user had not written).
    expect_error(
        &format!("{MINIMAL}\n[liquid]\npreset = \"water\"\n[liquid.params]\nmax_iterations = 0"),
        "liquid.params.max_iterations",
    );
}

#[test]
fn unknown_fields_are_rejected() {
    let e = load(&format!("colour = 1\n{MINIMAL}"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("test.toml") && e.contains("colour"), "{e}");
    let e = load(&MINIMAL.replace("width_m = 0.5", "width_m = 0.5\nradius_m = 0.2"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("vessel.radius_m"), "{e}");
    let e = load(&format!("{MINIMAL}\nspeed = 3"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("speed"), "{e}");
    let e = load("[vessel\nshape=").unwrap_err().to_string();
    assert!(e.contains("test.toml"), "{e}");
}

#[test]
fn stream_rate_cannot_exceed_the_jet() {
    let text = r#"
[vessel]
shape = "bowl"
radius_m = 0.35
[[source]]
kind = "stream"
position_m = [0.0, 0.0, 0.7]
speed_m_s = 1.0
radius_m = 0.05
rate_per_s = 100000.0
"#;
    expect_error(text, "source[0].rate_per_s");
    assert!(load(&text.replace("100000.0", "100.0")).is_ok());
}

#[test]
fn scene_round_trips_through_json() {
    let s = Scene::built_in("glass", &Overrides::default()).unwrap();
    let json = serde_json::to_string(&s).unwrap();
    let back: Scene = serde_json::from_str(&json).unwrap();
    assert_eq!(s, back);
}

#[test]
fn a_solid_sets_its_own_lining_and_the_default_follows_the_particles() {
    let cups = |lining: &str| {
        format!(
            "[liquid]\npreset = \"paper\"\n[liquid.params]\nparticle_spacing_m = 0.006\n\
             [[solid]]\nname = \"a\"\nshape = \"mesh\"\nfile = \"meshes/cup.obj\"\n{lining}\n\
             [[source]]\nkind = \"fill\"\nsolid = \"a\"\nvolume_ml = 50\n"
        )
    };
    // No lining given: the paper's, scaled from its 27.1 mm particles to these 6 mm.
    let s = load(&cups("")).unwrap();
    let k = 0.006 / 0.0271;
    let l = s.linings()[0];
    assert!((l.radius_m - 0.015 * k).abs() < 2e-5, "{l:?}");
    assert!((l.spacing_m - 0.012 * k).abs() < 2e-5, "{l:?}");
    // Its own, kept through a round trip as a file.
    let s = load(&cups(
        "fixed_particle_radius_m = 0.004\nfixed_particle_spacing_m = 0.003",
    ))
    .unwrap();
    assert_eq!(s.linings()[0].radius_m, 0.004);
    assert_eq!(s.linings()[0].spacing_m, 0.003);
    s.validate().unwrap();
    let json = serde_json::to_string(&s).unwrap();
    assert_eq!(serde_json::from_str::<Scene>(&json).unwrap(), s);
    // Checked with its own name.
    expect_error(
        &cups("fixed_particle_spacing_m = 0.1"),
        "solid[0].fixed_particle_spacing_m",
    );
    // A plane responds as a plane: no lining.
    let plane = cups("").replace(
        "[[source]]",
        "[[solid]]\nname = \"p\"\nshape = \"plane\"\nposition_m = [0.0, 0.0, -0.5]\nfixed_particle_radius_m = 0.01\n[[source]]",
    );
    expect_error(&plane, "solid[1].fixed_particle_radius_m");
    // The paper's own particles keep the paper's lining exactly.
    let glass = Scene::built_in("glass", &Overrides::default()).unwrap();
    assert_eq!(glass.fixed_particles.radius_m, 0.015);
    assert_eq!(glass.fixed_particles.spacing_m, 0.012);
}

#[test]
fn the_paper_preset_takes_a_particle_spacing() {
    use crate::preset::{LiquidModel, PaperParams};
    let with = |params: &str| {
        load(&MINIMAL.replace(
            "[vessel]",
            &format!("[liquid]\npreset = \"paper\"\n[liquid.params]\n{params}\n[vessel]"),
        ))
    };
    let LiquidModel::Paper(p) = with("particle_spacing_m = 0.01").unwrap().liquid.params else {
        panic!("not the paper model");
    };
    let expected = PaperParams::default().at_spacing(0.01);
    let close = |a: f32, b: f32| (a - b).abs() <= 1e-6 * b.abs();
    for (a, b) in [
        (p.particle_mass_kg, expected.particle_mass_kg),
        (p.support_radius_m, expected.support_radius_m),
        (p.boundary_stiffness, expected.boundary_stiffness),
        (p.boundary_damping, expected.boundary_damping),
        (p.max_time_step_s, expected.max_time_step_s),
        (p.surface_threshold_per_m, expected.surface_threshold_per_m),
    ] {
        assert!(close(a, b), "{p:?}");
    }
    assert!((p.rest_spacing_m() - 0.01).abs() < 1e-7);
    // A field given besides is kept as given, not scaled.
    let LiquidModel::Paper(p) = with("particle_spacing_m = 0.01\nboundary_stiffness = 50000.0")
        .unwrap()
        .liquid
        .params
    else {
        panic!("not the paper model");
    };
    assert_eq!(p.boundary_stiffness, 50000.0);
    assert!(
        close(p.boundary_damping, expected.boundary_damping),
        "{p:?}"
    );
    // Mass and spacing say the same thing twice.
    let e = with("particle_spacing_m = 0.01\nparticle_mass_kg = 0.001")
        .unwrap_err()
        .to_string();
    assert!(e.contains("liquid.params.particle_spacing_m"), "{e}");
    expect_error(
        &MINIMAL.replace(
            "[vessel]",
            "[liquid]\npreset = \"paper\"\n[liquid.params]\nparticle_spacing_m = \"big\"\n[vessel]",
        ),
        "liquid.params.particle_spacing_m",
    );
}

#[test]
fn dfsph_scenes_are_held_to_the_pairs_index_width() {
    // DFSPH's stored pairs keep a neighbour's index in 23 bits: a larger scene is
    // refused at the count, not stopped by an assert in the first step.
    let many = |preset: Preset, n: usize| {
        Scene::built_in(
            "glass",
            &Overrides {
                particles: Some(n),
                preset: Some(preset),
                ..Overrides::default()
            },
        )
    };
    let limit = crate::solver::dfsph_bender2015::MAX_PARTICLES;
    let err = many(Preset::Water, limit + 1).unwrap_err().to_string();
    assert!(
        err.contains("--particles") && err.contains("DFSPH"),
        "{err}"
    );
    assert_eq!(many(Preset::Water, limit).unwrap().particle_count(), limit);
    assert_eq!(
        many(Preset::Paper, limit + 1).unwrap().particle_count(),
        limit + 1
    );
}

#[test]
fn a_parse_error_on_a_long_line_quotes_only_its_start() {
    let text = format!("name = \"{}\" x\n", "a".repeat(100_000));
    let e = Scene::from_toml(&text, "long.toml", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("long.toml") && e.len() < 2000,
        "{} bytes",
        e.len()
    );
}

#[test]
fn numbers_far_from_one_are_written_with_an_exponent() {
    use super::validate::{rounded, user_number};
    assert_eq!(user_number(1e300), "1e300");
    assert_eq!(user_number(2.5e-9), "2.5e-9");
    assert_eq!(user_number(1e-9f32 as f64), "1e-9");
    assert_eq!(user_number(0.004), "0.004");
    assert_eq!(rounded(2.16e6), "2160000");
    assert_eq!(rounded(1e300), "1.000e300");
}
