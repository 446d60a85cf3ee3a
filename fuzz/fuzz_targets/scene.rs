//! The scene parser and checks: any text gives a scene or an error, never a panic or a
//! hang.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pour_sph::scene::{Overrides, Scene};

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(scene) = Scene::from_toml(text, "fuzz.toml", &Overrides::default())
    {
        // A scene that loads passes its own check again.
        assert!(scene.validate().is_ok(), "a loaded scene fails Scene::validate");
    }
});
