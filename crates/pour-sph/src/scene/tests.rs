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
    expect_error(&format!("{MINIMAL}\ncount = 0"), "source.count");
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
