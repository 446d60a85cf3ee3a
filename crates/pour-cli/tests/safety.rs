//! Nothing lost, nothing silent: each case of the issue, run against the real binary.

mod common;

use common::{files, pour, run_cube, stderr};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_pour"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn pour")
}

fn manifest(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("pour-run.json")).expect("manifest");
    serde_json::from_str(&text).expect("manifest json")
}

/// Waits until the run in `dir` has written `frames` frames (or fails the test).
fn wait_for_frames(dir: &Path, frames: u64) {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(120) {
        if let Ok(text) = std::fs::read_to_string(dir.join("pour-run.json"))
            && let Ok(m) = serde_json::from_str::<serde_json::Value>(&text)
            && m["frames_written"].as_u64().unwrap_or(0) >= frames
        {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("the run in {} never wrote {frames} frames", dir.display());
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .expect("kill")
        .success();
    assert!(ok, "kill {sig}");
}

/// A run long enough to be caught in the middle: water into the glass, 31 frames.
const LONG: [&str; 10] = [
    "run",
    "glass",
    "--preset",
    "water",
    "--duration",
    "1.2",
    "--fps",
    "25",
    "--no-render",
    "--quiet",
];

#[test]
fn kill_9_then_resume_gives_the_frames_of_a_run_that_never_stopped() {
    let tmp = tempfile::tempdir().unwrap();
    let (straight, killed) = (tmp.path().join("straight"), tmp.path().join("killed"));
    let mut args = LONG.to_vec();
    args.extend(["--checkpoint-every", "5", "--out"]);
    let o = pour(&[args.as_slice(), &[straight.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let mut child = spawn(&[args.as_slice(), &[killed.to_str().unwrap()]].concat());
    wait_for_frames(&killed, 12);
    signal(&child, "-KILL");
    child.wait().unwrap();
    let m = manifest(&killed);
    assert_eq!(m["state"], "running", "a killed run cannot say more");
    assert!(m["checkpoint_frame"].as_u64().unwrap() >= 10);
    assert!(!killed.join("summary.json").exists());
    // `pour render` knows it was interrupted.
    let o = pour(&[
        "render",
        killed.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "24",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    let o = pour(&["run", "--resume", killed.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(manifest(&killed)["state"], "complete");
    let (a, b) = (files(&straight), files(&killed));
    let frames = |v: &[(String, Vec<u8>)]| -> Vec<(String, Vec<u8>)> {
        v.iter()
            .filter(|(n, _)| n.starts_with("particles/") || n.starts_with("surface/"))
            .cloned()
            .collect()
    };
    let (fa, fb) = (frames(&a), frames(&b));
    assert_eq!(
        fa.len(),
        31 * 4,
        "31 frames, particles and surfaces in VTU and PLY"
    );
    assert_eq!(fa.len(), fb.len());
    for ((na, ba), (nb, bb)) in fa.iter().zip(&fb) {
        assert_eq!(na, nb);
        assert!(ba == bb, "{na} differs after the resume");
    }
}

#[test]
fn ctrl_c_stops_cleanly_with_whole_frames_and_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let child = spawn(&[LONG.as_slice(), &["--out", out.to_str().unwrap()]].concat());
    wait_for_frames(&out, 5);
    signal(&child, "-INT");
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted at t ="), "{err}");
    assert!(err.contains("--resume"), "{err}");
    let m = manifest(&out);
    assert_eq!(m["state"], "interrupted");
    let written = m["frames_written"].as_u64().unwrap();
    assert!(written >= 5);
    for k in 0..written {
        let path = out.join(format!("particles/frame_{k:05}.ply"));
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.len() > 100, "{}", path.display());
    }
    assert!(!out.join("summary.json").exists());
    assert!(files(&out).iter().all(|(n, _)| !n.contains("partial")));
}

/// The pictures of a frame are written on their own thread while the next frame is
/// rendered: after Ctrl-C, a frame the manifest counts as whole has its picture, whole.
/// (That a frame is counted only once its pictures are written is checked on the frame
/// sink itself, `frames::tests`: here the last pictures are finished before exit either
/// way.)
#[test]
fn ctrl_c_during_a_rendered_run_counts_only_frames_with_their_pictures() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let mut args = LONG.to_vec();
    args.retain(|a| *a != "--no-render");
    args.extend(["--preview", "--out", out.to_str().unwrap()]);
    let child = spawn(&args);
    wait_for_frames(&out, 4);
    signal(&child, "-INT");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let m = manifest(&out);
    assert_eq!(m["state"], "interrupted");
    let written = m["frames_written"].as_u64().unwrap();
    assert!(written >= 4);
    for k in 0..written {
        let path = out.join(format!("render/frame_{k:05}.png"));
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // Decoded to its last row: a whole picture.
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .expect("a PNG");
        let mut pixels = vec![0; reader.output_buffer_size().expect("a size")];
        let info = reader.next_frame(&mut pixels).expect("a whole PNG");
        assert_eq!((info.width, info.height), (480, 360), "{}", path.display());
    }
    assert!(files(&out).iter().all(|(n, _)| !n.contains("partial")));
}

#[test]
fn a_second_run_into_a_busy_folder_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let mut child = spawn(&[LONG.as_slice(), &["--out", out.to_str().unwrap()]].concat());
    wait_for_frames(&out, 2);
    let o = pour(&[
        "run",
        "cube",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-render",
    ]);
    let busy = stderr(&o);
    signal(&child, "-INT");
    child.wait().unwrap();
    assert_eq!(o.status.code(), Some(1), "{busy}");
    assert!(busy.contains("another pour command"), "{busy}");
    assert_eq!(
        manifest(&out)["scene"]["name"],
        "glass",
        "the second run wrote its manifest"
    );
}

#[test]
fn a_new_run_removes_only_what_the_last_run_wrote_and_leftovers() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = run_cube(&out, "0.4", &["--no-render", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The user's own files, and a partial file of a killed writer.
    let mine = out.join("particles/frame_00099.ply");
    std::fs::write(&mine, b"my own").unwrap();
    std::fs::write(out.join("notes.txt"), b"mine").unwrap();
    let partial = out.join("surface/.frame_00001.ply.partial-99999");
    std::fs::write(&partial, b"half").unwrap();
    let o = run_cube(&out, "0.2", &["--no-render"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not written by a pour run"),
        "{}",
        stderr(&o)
    );
    assert!(
        mine.is_file() && out.join("notes.txt").is_file(),
        "the user's files were removed"
    );
    assert!(!partial.exists(), "the partial file was left");
    // The earlier run's later frames are gone: they were its own.
    assert!(!out.join("particles/frame_00004.ply").exists());
    assert!(out.join("particles/frame_00002.ply").exists());
    // A file of the user's where the run writes one of its own (found in review: a
    // summary.json of the user's was replaced) stops the run before it writes anything.
    for (k, rel) in ["summary.json", "readouts.csv"].iter().enumerate() {
        let folder = out.with_file_name(format!("theirs{k}"));
        let theirs = folder.join(rel);
        std::fs::create_dir_all(theirs.parent().unwrap()).unwrap();
        std::fs::write(&theirs, b"the user's").unwrap();
        let o = run_cube(&folder, "0.2", &["--no-render", "--quiet"]);
        assert!(!o.status.success(), "{rel}: the run went ahead");
        let e = stderr(&o);
        assert!(
            e.contains(rel) && e.contains("not written by a pour run"),
            "{e}"
        );
        assert_eq!(
            std::fs::read(&theirs).unwrap(),
            b"the user's",
            "{rel} replaced"
        );
        assert!(
            !folder.join(".pour.lock").exists(),
            "{rel}: the refused run left its lock file"
        );
    }
    // A file of a name the run does not write this time (no pictures) stays, and the
    // run goes ahead.
    let folder = out.with_file_name("theirs_gif");
    std::fs::create_dir_all(&folder).unwrap();
    std::fs::write(folder.join("pour.gif"), b"the user's").unwrap();
    let o = run_cube(&folder, "0.2", &["--no-render", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(folder.join("pour.gif")).unwrap(),
        b"the user's"
    );
    // With pictures the same folder is refused, and the run that is there stays whole:
    // the refusal comes before the last run's files are removed.
    let listed = manifest(&folder)["files"].as_array().unwrap().clone();
    let o = run_cube(&folder, "0.2", &["--quiet"]);
    assert!(!o.status.success(), "the run went ahead over pour.gif");
    assert!(stderr(&o).contains("pour.gif"), "{}", stderr(&o));
    for rel in &listed {
        let rel = rel.as_str().unwrap();
        assert!(folder.join(rel).is_file(), "{rel} of the last run removed");
    }
}

#[test]
fn unstable_parameters_stop_the_run_naming_the_parameter() {
    let tmp = tempfile::tempdir().unwrap();
    let glass = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../pour-sph/scenes/glass.toml"
    ))
    .unwrap();
    let scene = glass.replace(
        "colour = \"red-wine\"",
        "colour = \"red-wine\"\n[liquid.params]\nviscosity_pa_s = 10000",
    );
    let path = tmp.path().join("thick.toml");
    std::fs::write(&path, scene).unwrap();
    let out = tmp.path().join("run");
    let o = pour(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-render",
        "--quiet",
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("simulation stopped at step") && err.contains("viscosity_pa_s"),
        "{err}"
    );
    assert!(!err.contains("done"), "{err}");
    assert!(!out.join("summary.json").exists());
    assert_eq!(manifest(&out)["state"], "failed");
}

#[test]
fn endless_inputs_and_hopeless_steps_are_refused_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let start = Instant::now();
    if Path::new("/dev/zero").exists() {
        for args in [
            vec![
                "run",
                "/dev/zero",
                "--out",
                tmp.path().join("a").to_str().unwrap(),
            ],
            vec![
                "mesh",
                "/dev/zero",
                "--out",
                tmp.path().join("m.ply").to_str().unwrap(),
                "--radius",
                "0.01",
            ],
        ] {
            let o = pour(&args);
            assert_eq!(o.status.code(), Some(1), "{args:?}");
            assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
        }
    }
    let path = tmp.path().join("tiny.toml");
    std::fs::write(&path, "time_step_s = 1e-9\n[vessel]\nshape = \"cube\"\nwidth_m = 0.5\n[[source]]\nkind = \"block\"\ncenter_m = [0, 0, 0.6]\n").unwrap();
    let o = pour(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        tmp.path().join("b").to_str().unwrap(),
    ]);
    assert!(
        stderr(&o).contains("time_step_s") && stderr(&o).contains("5000000000 steps"),
        "{}",
        stderr(&o)
    );
    assert!(start.elapsed() < Duration::from_secs(30));
}

#[test]
fn messages_name_the_field_in_the_users_words() {
    let tmp = tempfile::tempdir().unwrap();
    let base = "[vessel]\nshape = \"cube\"\nwidth_m = 0.5\n[[source]]\nkind = \"block\"\ncenter_m = [0, 0, 0.6]\n";
    let cases: [(String, &[&str], &[&str]); 9] = [
        (format!("{base}count = 300.5\n"), &["source[0].count", "whole number", "line 7"], &["usize"]),
        (format!("[liquid.params]\nviscosity_pa_s = \"thick\"\n{base}"), &["liquid.params.viscosity_pa_s", "a number"], &["f32"]),
        (format!("[liquid]\ncolour = 5\n{base}"), &["liquid.colour", "red-wine"], &["untagged", "RawColour"]),
        (base.replace("width_m = 0.5", "width_m = 0.03"), &["vessel.width_m", "0.03 is out of range"], &["0.0299999"]),
        (base.replace("[0, 0, 0.6]", "[0, 0, 0.6, 1]"), &["source[0].center_m", "exactly three"], &[]),
        (format!("[camera]\ntarget_m = [0, 0]\n{base}"), &["camera.target_m", "exactly three"], &[]),
        (base.replace("kind = \"block\"\ncenter_m = [0, 0, 0.6]", "kind = \"stream\"\nposition_m = [0, 0, 0.6]\nspeed_m_s = 1\nradius_m = 0"), &["source[0].radius_m", "above 0"], &[]),
        (base.replace("kind = \"block\"\ncenter_m = [0, 0, 0.6]", "kind = \"stream\"\nposition_m = [0, 0, 0.6]\nspeed_m_s = 1\nradius_m = 0.05\nstart_s = 9"), &["source[0].start_s", "never open"], &[]),
        (format!("{base}speed_m_s = 2\n"), &["source[0]", "`speed_m_s` is not a field of a block source"], &[]),
    ];
    for (k, (text, must, must_not)) in cases.iter().enumerate() {
        let path = tmp.path().join(format!("s{k}.toml"));
        std::fs::write(&path, text).unwrap();
        let o = pour(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            tmp.path().join("o").to_str().unwrap(),
            "--no-render",
            "--quiet",
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "case {k}: {err}");
        for m in *must {
            assert!(err.contains(m), "case {k}: expected `{m}` in: {err}");
        }
        for m in *must_not {
            assert!(!err.contains(m), "case {k}: `{m}` in: {err}");
        }
    }
    // A documented bound can be entered.
    let path = tmp.path().join("fine.toml");
    std::fs::write(
        &path,
        format!("[liquid]\npreset = \"water\"\n[liquid.params]\nparticle_spacing_m = 1e-4\n{base}"),
    )
    .unwrap();
    let o = pour(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        tmp.path().join("o").to_str().unwrap(),
    ]);
    assert!(!stderr(&o).contains("particle_spacing_m"), "{}", stderr(&o));
    // A command-line value is blamed on its flag.
    let o = pour(&[
        "run",
        "glass",
        "--fps",
        "0",
        "--out",
        tmp.path().join("o").to_str().unwrap(),
    ]);
    assert!(
        stderr(&o).contains("<command line>: field `--fps`"),
        "{}",
        stderr(&o)
    );
    // A folder named like a built-in scene does not shadow it.
    std::fs::create_dir(tmp.path().join("cube")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_pour"))
        .current_dir(tmp.path())
        .args([
            "run",
            "cube",
            "--out",
            "o2",
            "--duration",
            "0.1",
            "--fps",
            "10",
            "--no-render",
            "--no-surface",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    // An OS error is said once.
    let o = pour(&[
        "run",
        "cube",
        "--out",
        "/proc/pour-cannot-be-here",
        "--quiet",
    ]);
    let err = stderr(&o);
    let once = err.matches("os error").count();
    assert!(o.status.code() == Some(1) && once == 1, "{err}");
}

#[test]
fn the_index_files_are_whole_documents_at_every_moment_of_a_run() {
    // They grow in place by a frame's entries (one write over the closing tail): read
    // while the run goes, each is whole, never shorter than before, and at the end has
    // one entry per frame.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let mut child = spawn(&[LONG.as_slice(), &["--out", out.to_str().unwrap()]].concat());
    let (mut last_pvd, mut last_series, mut last_poses, mut reads) = (0, 0, 0, 0);
    let mut check = |final_read: bool| {
        let (Ok(pvd), Ok(series), Ok(csv), Ok(poses)) = (
            std::fs::read_to_string(out.join("particles.pvd")),
            std::fs::read_to_string(out.join("particles.vtu.series")),
            std::fs::read_to_string(out.join("readouts.csv")),
            std::fs::read_to_string(out.join("solids/poses.json")),
        ) else {
            assert!(!final_read, "an index file is missing at the end");
            return;
        };
        assert!(pvd.ends_with("  </Collection>\n</VTKFile>\n"), "{pvd}");
        let n = pvd.matches("<DataSet ").count();
        let doc: serde_json::Value = serde_json::from_str(&series).expect("whole JSON");
        let m = doc["files"].as_array().expect("files").len();
        let poses: serde_json::Value = serde_json::from_str(&poses).expect("whole JSON");
        let frames = poses["frames"].as_array().expect("frames");
        for (k, f) in frames.iter().enumerate() {
            assert_eq!(f["frame"].as_u64(), Some(k as u64), "{f}");
            assert_eq!(f["poses"][0]["solid"], poses["solids"][0]["name"], "{f}");
        }
        let l = frames.len();
        assert!(
            n >= last_pvd && m >= last_series && l >= last_poses,
            "an index got shorter"
        );
        assert!(csv.ends_with('\n'), "a CSV row cut short");
        (last_pvd, last_series, last_poses) = (n, m, l);
        reads += 1;
    };
    while child.try_wait().unwrap().is_none() {
        check(false);
        std::thread::sleep(Duration::from_millis(5));
    }
    check(true);
    assert!(child.wait().unwrap().success());
    // 1.2 s at 25 frames per second: frames 0 to 30.
    assert_eq!((last_pvd, last_series, last_poses), (31, 31, 31));
    let csv = std::fs::read_to_string(out.join("readouts.csv")).unwrap();
    assert_eq!(csv.lines().count(), 32);
    assert!(reads > 2, "the run was not caught in the middle");
}
