//! The `pour` binary: outputs, determinism, and every kind of bad input.

mod common;

use common::{files, pour, stderr};
use std::path::Path;

/// Every file under `dir` with its bytes, sorted by path; summary.json without its
/// wall-clock times.
fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = files(dir);
    for (name, bytes) in &mut out {
        if Path::new(name.as_str())
            .file_name()
            .is_some_and(|n| n == "summary.json")
        {
            let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
            v["wall_time_s"] = serde_json::Value::Null;
            v["stage_times_s"] = serde_json::Value::Null;
            *bytes = serde_json::to_vec(&v).unwrap();
        }
    }
    out
}

#[test]
fn run_writes_frames_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = pour(&[
        "run",
        "cube",
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "0.2",
        "--fps",
        "20",
        "--particles",
        "300",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in 0..=4 {
        let bytes = std::fs::read(out.join(format!("particles/frame_{f:05}.ply"))).unwrap();
        let header_end = bytes
            .windows(11)
            .position(|w| w == b"end_header\n")
            .unwrap()
            + 11;
        let header = String::from_utf8_lossy(&bytes[..header_end]);
        assert!(header.starts_with("ply\nformat binary_little_endian 1.0\n"));
        assert!(header.contains("element vertex 300\n"));
        for prop in ["x", "y", "z", "vx", "vy", "vz", "density", "pressure"] {
            assert!(header.contains(&format!("property float {prop}\n")));
        }
        assert!(header.contains("property uint id\n"));
        assert_eq!(bytes.len() - header_end, 300 * 9 * 4);
    }
    assert!(!out.join("particles/frame_00005.ply").exists());
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["particle_count"], 300);
    let vessel = &summary["scene"]["solids"][0];
    assert_eq!(vessel["name"], "vessel");
    assert_eq!(vessel["shape"]["vessel"]["shape"], "cube");
    assert_eq!(vessel["shape"]["vessel"]["width_m"], 0.5);
    assert_eq!(
        summary["total_mass_first_kg"],
        summary["total_mass_last_kg"]
    );
    assert!(summary["run"]["steps"].as_u64().unwrap() > 10);
    assert!(summary["neighbor_search"]["exact_pairs"].as_u64().unwrap() > 0);
    assert_eq!(summary["neighbor_search"]["missed_pairs"], 0);
    for key in [
        "max_density_error",
        "max_compression",
        "mean_density_error",
        "particles_outside_vessel",
        "simulated_time_s",
        "wall_time_s",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    // The surface's deficient densities count in the density error, not in the
    // compression.
    let compression = summary["max_compression"].as_f64().unwrap();
    assert!((0.0..=summary["max_density_error"].as_f64().unwrap()).contains(&compression));
}

#[test]
fn output_is_identical_across_runs_and_thread_counts() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, threads: &str| {
        let out = dir.path().join(name);
        let o = pour(&[
            "--threads",
            threads,
            "run",
            "glass",
            "--out",
            out.to_str().unwrap(),
            "--duration",
            "0.6",
            "--fps",
            "10",
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        tree(&out)
    };
    let a = run("a", "1");
    let b = run("b", "2");
    let c = run("c", "2");
    assert!(a.len() >= 8);
    let differ = |x: &[(String, Vec<u8>)], y: &[(String, Vec<u8>)]| -> Vec<String> {
        let names = |v: &[(String, Vec<u8>)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
        if names(x) != names(y) {
            return vec![format!("file lists: {:?} vs {:?}", names(x), names(y))];
        }
        x.iter()
            .zip(y)
            .filter(|(p, q)| p.1 != q.1)
            .map(|(p, _)| p.0.clone())
            .collect()
    };
    assert_eq!(
        differ(&a, &b),
        Vec::<String>::new(),
        "1 and 2 threads differ"
    );
    assert_eq!(differ(&b, &c), Vec::<String>::new(), "two runs differ");
}

#[test]
fn paper_block_search_reports_missed_neighbours() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = pour(&[
        "run",
        "cube",
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "0.5",
        "--neighbors",
        "paper-block",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["scene"]["neighbors"], "paper-block");
    assert!(s["neighbor_search"]["missed_pairs"].as_u64().unwrap() > 0);
    assert!(s["neighbor_search"]["extra_pairs"].as_u64().unwrap() > 0);
}

/// A fill says how it settled before time zero, on the run's lines and in summary.json;
/// a scene without one says nothing of it.
#[test]
fn a_fill_reports_how_it_settled() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("fill.toml");
    std::fs::write(
        &scene,
        "duration_s = 0.04\n[liquid]\npreset = \"water\"\n[liquid.params]\nparticle_spacing_m = 0.008\n\
         [[solid]]\nname = \"glass\"\nshape = \"glass\"\nradius_m = 0.041\nheight_m = 0.094\n\
         wall_thickness_m = 0.004\n[[source]]\nkind = \"fill\"\nsolid = \"glass\"\nvolume_ml = 150\n",
    )
    .unwrap();
    let out = dir.path().join("o");
    let args = [
        "--out",
        out.to_str().unwrap(),
        "--no-render",
        "--no-surface",
    ];
    let o = pour(&[&["run", scene.to_str().unwrap()][..], &args].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("before time zero: "), "{err}");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let steps = summary["settling"]["steps"].as_u64().unwrap();
    assert!(
        steps >= 25 && err.contains(&format!(": {steps} steps (")),
        "{err}"
    );
    let out = dir.path().join("block");
    let o = pour(&[
        "run",
        "cube",
        "--particles",
        "200",
        "--duration",
        "0.04",
        "--out",
        out.to_str().unwrap(),
        "--no-render",
        "--no-surface",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("before time zero"), "{}", stderr(&o));
}

#[test]
fn scenes_lists_the_built_ins() {
    let o = pour(&["scenes"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for name in [
        "glass",
        "bowl",
        "cube",
        "trapezoid",
        "wine-pour",
        "cup-to-cup",
    ] {
        assert!(text.contains(name));
    }
}

/// Runs with a scene file of `text`; expects failure naming `needles`, and no output.
fn expect_failure(text: Option<&str>, extra: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("bad.toml");
    if let Some(t) = text {
        std::fs::write(&scene, t).unwrap();
    }
    let out = dir.path().join("o");
    let mut args = vec![
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    let o = pour(&args);
    let err = stderr(&o);
    assert!(!o.status.success(), "accepted: {text:?} {extra:?}");
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
    assert!(
        !out.join("summary.json").exists(),
        "a failed run wrote a summary"
    );
}

const GOOD: &str = "[vessel]\nshape = \"cube\"\nwidth_m = 0.5\n[[source]]\nkind = \"block\"\ncenter_m = [0.0, 0.0, 0.9]\ncount = 300\n";

#[test]
fn bad_inputs_fail_cleanly() {
    expect_failure(None, &[], &["no such file"]);
    expect_failure(Some("[vessel\nshape = "), &[], &["bad.toml"]);
    expect_failure(
        Some(&format!("{GOOD}colour = 3\n")),
        &[],
        &["bad.toml", "colour"],
    );
    expect_failure(
        Some(&GOOD.replace("0.5", "-0.5")),
        &[],
        &["vessel.width_m", "out of range"],
    );
    expect_failure(
        Some(GOOD),
        &["--particles", "0"],
        &["--particles", "zero particles"],
    );
    expect_failure(
        Some(&GOOD.replace("0.5", "0.02")),
        &[],
        &["vessel.width_m", "two particle spacings"],
    );
    expect_failure(
        Some(&format!("time_step_s = 0.02\n{GOOD}")),
        &[],
        &["time_step_s", "not stable"],
    );
    expect_failure(
        Some(&format!("duration_s = 1e12\n{GOOD}")),
        &[],
        &["duration_s"],
    );
    expect_failure(Some(GOOD), &["--fps=-3"], &["fps"]);
    expect_failure(
        Some(&GOOD.replace("0.0, 0.0, 0.9]", "0.25, 0.0, 0.3]")),
        &[],
        &["source[0].center_m", "wall"],
    );
}

#[test]
fn a_diverging_run_stops_and_says_where() {
    // A stiffness far beyond what the fixed step can carry.
    let text = format!("time_step_s = 0.004\n{GOOD}\n[liquid.params]\ngas_stiffness = 1000000.0\n");
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("div.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("o");
    let o = pour(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "1",
        "--quiet",
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("simulation stopped at step"), "{err}");
    assert!(!out.join("summary.json").exists());
    // Frames written before the failure are whole; no partial file is left anywhere.
    for (name, bytes) in tree(&out) {
        assert!(!name.contains("partial"), "left {name}");
        if name.starts_with("particles/") && name.ends_with(".ply") {
            let header_end = bytes
                .windows(11)
                .position(|w| w == b"end_header\n")
                .unwrap()
                + 11;
            assert_eq!((bytes.len() - header_end) % 36, 0);
        }
    }
}

#[test]
fn bad_arguments_are_usage_errors() {
    let o = pour(&["run", "cube", "--neighbors", "fast"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("paper-block"));
    let o = pour(&["--threads", "0", "scenes"]);
    assert!(!o.status.success());
    // Block sizes a bench cannot build are named as the flag (not as scene fields).
    for size in ["0", "99999999999"] {
        let o = pour(&["bench", "--sizes", size]);
        assert!(!o.status.success());
        assert!(stderr(&o).contains("--sizes"), "{}", stderr(&o));
    }
    // A hundred thousand threads are refused before any is started.
    let o = pour(&["--threads", "100000", "scenes"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--threads 100000: expected 1 to"),
        "{}",
        stderr(&o)
    );
}
