//! Scenes shared by the integration tests.

use pour_sph::scene::{Overrides, Scene};

/// The built-in drinking cup (`meshes/cup.obj`) standing alone, filled with `ml` of
/// `preset` at `spacing_m` (`liquid.params.particle_spacing_m`), run for `duration_s`.
pub fn filled_cup(preset: &str, spacing_m: f64, ml: f64, duration_s: f64) -> Scene {
    let text = format!(
        r#"
name = "cup"
duration_s = {duration_s}
fps = 10
[liquid]
preset = "{preset}"
[liquid.params]
particle_spacing_m = {spacing_m}
[[solid]]
name = "cup"
shape = "mesh"
file = "meshes/cup.obj"
[[source]]
kind = "fill"
solid = "cup"
volume_ml = {ml}
[domain]
half_width_m = 0.15
height_m = 0.2
"#
    );
    Scene::from_toml_in(&text, "<test>", None, &Overrides::default()).expect("valid scene")
}
