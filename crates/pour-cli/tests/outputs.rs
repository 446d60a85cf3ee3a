//! `pour run` writes surfaces, pictures, the animation and the contact sheet; `pour
//! render` re-renders a run; `--no-surface` and `--no-render` leave them out.

use std::path::Path;
use std::process::Command;

fn pour(args: &[&str]) -> std::process::Output {
    let o = Command::new(env!("CARGO_BIN_EXE_pour"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "pour {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// A small cube scene with a small camera, so that rendering is quick.
fn scene_file(dir: &Path) -> String {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/cube.toml"
    ))
    .unwrap()
    .replace("duration_s = 5.0", "duration_s = 0.5")
    .replace("fps = 25", "fps = 14")
        + "\n[camera]\nwidth_px = 160\nheight_px = 120\n";
    let path = dir.join("small.toml");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

fn png_size(path: &Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    (info.width, info.height)
}

fn gif_frames(path: &Path) -> usize {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(path).unwrap())
        .unwrap();
    let mut n = 0;
    while decoder.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    n
}

#[test]
fn run_writes_every_output_and_render_redoes_the_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_file(dir.path());
    let out = dir.path().join("o");
    let o = pour(&[
        "run",
        &scene,
        "--out",
        out.to_str().unwrap(),
        "--particles",
        "500",
        "--formats",
        "vtu,ply,obj,bgeo",
    ]);
    let log = String::from_utf8_lossy(&o.stderr);
    let frames = 8; // 0.5 s at 14 fps: frames 0..=7
    for f in 0..frames {
        for file in [
            format!("particles/frame_{f:05}.ply"),
            format!("particles/frame_{f:05}.vtu"),
            format!("particles/frame_{f:05}.bgeo"),
            format!("surface/frame_{f:05}.obj"),
            format!("surface/frame_{f:05}.ply"),
            format!("surface/frame_{f:05}.vtu"),
        ] {
            assert!(out.join(&file).exists(), "missing {file}");
        }
        assert_eq!(
            png_size(&out.join(format!("render/frame_{f:05}.png"))),
            (160, 120)
        );
    }
    assert!(!out.join(format!("render/frame_{frames:05}.png")).exists());
    assert_eq!(gif_frames(&out.join("pour.gif")), frames);
    let (w, h) = png_size(&out.join("contact_sheet.png"));
    assert!(
        w >= 6 * 320 && h >= 240 && w > 4 * h,
        "contact sheet {w}x{h}"
    );
    for file in [
        "particles.pvd",
        "particles.vtu.series",
        "surface.pvd",
        "solids.pvd",
        "solids/poses.json",
        "solids/vessel.vtu",
        "solids/vessel.ply",
        "solids/vessel.obj",
    ] {
        assert!(out.join(file).is_file(), "missing {file}");
    }
    // ffmpeg is optional and the log says which way it went.
    assert!(log.contains("pour.mp4"), "{log}");
    // A mesh file opens as OBJ: vertices, normals and faces.
    let obj = std::fs::read_to_string(out.join("surface/frame_00007.obj")).unwrap();
    assert!(obj.lines().any(|l| l.starts_with("v ")) && obj.lines().any(|l| l.starts_with("f ")));

    // Re-render with the particle view at another size; the particle files stay.
    let before = std::fs::read(out.join("particles/frame_00003.ply")).unwrap();
    pour(&[
        "render",
        out.to_str().unwrap(),
        "--view",
        "particles",
        "--width",
        "200",
        "--height",
        "100",
    ]);
    assert_eq!(png_size(&out.join("render/frame_00003.png")), (200, 100));
    assert_eq!(gif_frames(&out.join("pour.gif")), frames);
    assert_eq!(
        std::fs::read(out.join("particles/frame_00003.ply")).unwrap(),
        before
    );
}

#[test]
fn no_surface_and_no_render_leave_them_out() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_file(dir.path());
    let out = dir.path().join("o");
    pour(&[
        "run",
        &scene,
        "--out",
        out.to_str().unwrap(),
        "--particles",
        "200",
        "--no-surface",
        "--no-render",
        "--quiet",
    ]);
    assert!(out.join("particles/frame_00000.ply").exists());
    for gone in ["surface", "render", "pour.gif", "contact_sheet.png"] {
        assert!(!out.join(gone).exists(), "{gone} written");
    }
    // A camera a scene file would refuse is refused by `pour render` too, before any
    // picture (found in review: one at its own target rendered flat grey frames).
    for camera in [
        ["--camera", "0,0,1", "--target", "0,0,1"],
        ["--camera", "1e30,0,1", "--target", "0,0,0"],
        ["--fov", "171", "--target", "0,0,0"],
    ] {
        let mut args = vec!["render", out.to_str().unwrap()];
        args.extend(camera);
        let o = pour_unchecked(&args);
        assert_eq!(o.status.code(), Some(1), "{camera:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            e.contains(camera[0]) || e.contains("--target"),
            "{camera:?}: {e}"
        );
        assert!(!out.join("render").exists(), "{camera:?}: pictures written");
    }
    assert!(
        pour_unchecked(&["render", out.to_str().unwrap(), "--fov", "1"])
            .status
            .success()
    );
}

/// `pour` with `args`, whatever its exit.
fn pour_unchecked(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pour"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_scene_file_runs_with_its_own_mesh_beside_it() {
    // The mesh is found beside the scene file (an absolute path once resolved); the
    // run checks the scene again with that path, which looked for it among the
    // built-in meshes and failed every run of a scene file with its own mesh.
    let dir = tempfile::tempdir().unwrap();
    let cup = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/meshes/cup.obj"
    ))
    .unwrap();
    std::fs::create_dir(dir.path().join("parts")).unwrap();
    std::fs::write(dir.path().join("parts/my_cup.obj"), cup).unwrap();
    let scene = dir.path().join("mine.toml");
    std::fs::write(
        &scene,
        r#"
name = "mine"
duration_s = 0.1
fps = 10
[liquid]
preset = "water"
[liquid.params]
particle_spacing_m = 0.008
[[solid]]
name = "cup"
shape = "mesh"
file = "parts/my_cup.obj"
[[source]]
kind = "fill"
solid = "cup"
volume_ml = 100
[domain]
half_width_m = 0.15
height_m = 0.2
"#,
    )
    .unwrap();
    let out = dir.path().join("o");
    pour(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-surface",
        "--no-render",
        "--quiet",
    ]);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let cup = &summary["readouts"]["containers"][0];
    assert_eq!(cup["name"], "cup");
    assert!(cup["held_ml"].as_f64().unwrap() > 90.0, "{summary}");
}

#[test]
fn a_new_run_clears_the_outputs_of_the_last_one() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_file(dir.path());
    let out = dir.path().join("o");
    let o = out.to_str().unwrap();
    pour(&["run", &scene, "--out", o, "--particles", "200", "--quiet"]);
    assert!(out.join("render/frame_00007.png").exists());
    pour(&[
        "run",
        &scene,
        "--out",
        o,
        "--particles",
        "200",
        "--duration",
        "0.2",
        "--no-render",
        "--no-surface",
        "--quiet",
    ]);
    assert!(out.join("particles/frame_00002.ply").exists());
    assert!(!out.join("particles/frame_00003.ply").exists());
    for gone in [
        "render/frame_00000.png",
        "surface/frame_00000.obj",
        "pour.gif",
        "contact_sheet.png",
    ] {
        assert!(
            !out.join(gone).exists(),
            "{gone} of the earlier run is still there"
        );
    }
}

#[test]
fn render_keeps_the_old_pictures_when_a_frame_is_damaged() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_file(dir.path());
    let out = dir.path().join("o");
    pour(&[
        "run",
        &scene,
        "--out",
        out.to_str().unwrap(),
        "--particles",
        "200",
        "--quiet",
    ]);
    let before = std::fs::read(out.join("render/frame_00005.png")).unwrap();
    let frame = out.join("particles/frame_00002.ply");
    let bytes = std::fs::read(&frame).unwrap();
    std::fs::write(&frame, &bytes[..100]).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_pour"))
        .args(["render", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("frame_00002.ply"));
    assert_eq!(
        std::fs::read(out.join("render/frame_00005.png")).unwrap(),
        before
    );
    assert!(out.join("pour.gif").exists() && !out.join("pour.gif.partial").exists());
}

#[test]
fn render_refuses_a_folder_that_is_not_a_run() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_pour"))
        .args(["render", dir.path().to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("pour-run.json"));
}

#[test]
fn preview_is_half_size_and_every_run_reports_its_stages() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p");
    let o = pour(&[
        "run",
        "cube",
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "0.2",
        "--fps",
        "10",
        "--particles",
        "300",
        "--preview",
    ]);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(log.contains("time per stage: simulate"), "{log}");
    assert_eq!(png_size(&out.join("render/frame_00002.png")), (480, 360));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let stages = &summary["stage_times_s"];
    for k in ["simulate", "surface", "render", "encode", "files", "total"] {
        assert!(
            stages[k].as_f64().is_some_and(|t| t >= 0.0),
            "{k}: {stages}"
        );
    }
}

#[test]
fn readouts_add_up_at_every_frame_and_end_in_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    pour(&[
        "run",
        "glass",
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "1",
        "--fps",
        "10",
        "--particles",
        "400",
        "--no-render",
        "--quiet",
    ]);
    let csv = std::fs::read_to_string(out.join("readouts.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 11, "one row per frame");
    let mut last_held = 0.0;
    for (k, r) in rows.iter().enumerate() {
        assert!((r[col("time_s")] - k as f64 / 10.0).abs() < 1e-9);
        let (held, air, spilled, total) = (
            r[col("vessel_held_particles")],
            r[col("airborne_particles")],
            r[col("spilled_particles")],
            r[col("total_particles")],
        );
        assert_eq!(held + air + spilled, total, "frame {k}");
        let (hm, am, sm, tm) = (
            r[col("vessel_held_m3")],
            r[col("airborne_m3")],
            r[col("spilled_m3")],
            r[col("total_m3")],
        );
        assert!((hm + am + sm - tm).abs() < 1e-12 * tm.max(1.0), "frame {k}");
        assert!((r[col("vessel_held_ml")] - 1e6 * hm).abs() < 1e-6 * (1.0 + hm * 1e6));
        last_held = held;
    }
    assert!(last_held > 0.0, "the stream never arrived");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let r = &summary["readouts"];
    assert_eq!(
        r["containers"][0]["held_particles"].as_f64(),
        Some(last_held)
    );
    assert!(out.join("readouts.png").is_file());
}
