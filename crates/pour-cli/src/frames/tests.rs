//! The frame sink: when a frame counts as written.

use super::*;
use crate::run_folder::Outputs;
use pour_sph::scene::Overrides;
use pour_sph::simulation::Simulation;

/// A frame's pictures are written on their own thread while the next frame is
/// rendered: the manifest counts the frame only once they are written, so a run
/// stopped or killed in between never claims a frame whose picture is missing.
#[test]
fn a_frame_counts_as_whole_once_its_pictures_are_written() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = Scene::built_in("glass", &Overrides::default()).unwrap();
    let outputs = Outputs {
        surface: false,
        render: true,
        view: "surface".into(),
    };
    let (folder, _) =
        RunFolder::start_run(tmp.path(), &scene, vec!["vtu".into()], outputs).unwrap();
    let choice = OutputChoice {
        particles: vec![ParticleFormat::Vtu],
        meshes: Vec::new(),
        surface: false,
        render: true,
        view: View::Surface,
        preview: true,
    };
    let mut sink = FrameSink::new(folder, &scene, choice, scene.camera, 2, None).unwrap();
    let mut sim = Simulation::new(scene.clone()).unwrap();
    sim.advance_to(0.2).unwrap();
    let p = sim.particles();
    let data = FrameData {
        time_s: 0.2,
        position: &p.position,
        velocity: &p.velocity,
        solids: Some(sim.solid_states()),
    };
    sink.frame(0, &data, Some(&ParticleFrame::of(p))).unwrap();
    assert_eq!(
        sink.folder_mut().manifest.frames_written,
        0,
        "frame 0 counted before its pictures were written"
    );
    sink.settle().unwrap();
    assert_eq!(sink.folder_mut().manifest.frames_written, 1);
    let png = std::fs::read(tmp.path().join("render/frame_00000.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 1000);
}
