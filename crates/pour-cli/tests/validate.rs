//! `pour validate` and `pour run --preset water`: the files they write and their errors.

use std::process::{Command, Output};

fn pour(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pour"))
        .args(args)
        .output()
        .expect("the pour binary runs")
}

#[test]
fn validate_hydrostatic_writes_json_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let o = pour(&[
        "validate",
        "hydrostatic",
        "--quick",
        "--no-paper",
        "--no-wcsph",
        "--quiet",
        "--out",
        out,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("hydrostatic.json")).unwrap())
            .unwrap();
    let r = &json[0];
    assert_eq!(r["preset"], "water");
    assert!(r["pressure_slope_relative_error"].as_f64().unwrap().abs() < 0.15);
    let png = std::fs::read(dir.path().join("hydrostatic.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn validate_dam_break_writes_the_series() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let o = pour(&["validate", "dam-break", "--quick", "--quiet", "--out", out]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("dam-break.json")).unwrap()).unwrap();
    let runs = json.as_array().unwrap();
    assert_eq!(runs.len(), 3, "water, water-wcsph and paper");
    assert_eq!(runs[1]["preset"], "water-wcsph");
    let series = runs[0]["series"].as_array().unwrap();
    assert!(series.len() > 50);
    assert!(series[0]["big_t"].is_number() && series[0]["z"].is_number());
    assert!(dir.path().join("dam-break.png").exists());
}

#[test]
fn validate_tilt_runs_each_spacing_and_extrapolates() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let args = ["validate", "tilt", "--quick", "--quiet", "--out", out];
    let o = pour(
        &[
            &args[..],
            &["--spacings-mm", "8,7,6", "--max-hold-s", "0.4"],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("tilt.json")).unwrap()).unwrap();
    let angle = &json["angles"][0];
    let runs = angle["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 3);
    assert_eq!(runs[2]["spacing_m"].as_f64().unwrap() as f32, 0.006);
    assert!(
        runs.iter()
            .all(|r| r["hold_s"].as_f64().unwrap() <= 0.4 + 1e-9)
    );
    // V₀ + C sᵖ through the three (spacing, held) points, when they converge: the
    // command reports what the library's extrapolation gives for its runs.
    let point = |r: &serde_json::Value| {
        (
            r["spacing_m"].as_f64().unwrap(),
            r["held_m3"].as_f64().unwrap(),
        )
    };
    let points: Vec<(f64, f64)> = runs.iter().map(point).collect();
    let expected = pour_sph::validation::tilt::extrapolate_to_zero_spacing(&points);
    let e = &angle["extrapolated"];
    match expected {
        Some(x) => {
            let (v0, p) = (
                e["volume_m3"].as_f64().unwrap(),
                e["order"].as_f64().unwrap(),
            );
            assert!(
                (v0 - x.volume_m3).abs() < 1e-9 && (p - x.order).abs() < 1e-6,
                "{e}"
            );
            let c = (points[1].1 - points[2].1) / (points[1].0.powf(p) - points[2].0.powf(p));
            for &(s, v) in &points {
                assert!((v0 + c * s.powf(p) - v).abs() < 1e-3 * v, "{e} at {s}");
            }
        }
        None => assert!(e.is_null(), "{e}"),
    }
    assert!(dir.path().join("tilt.png").exists());
    // A spacing that is not one is refused, naming the option.
    let o = pour(&[&args[..], &["--spacings-mm", "6,-1"]].concat());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("--spacings-mm"),
        "{err}"
    );
}

/// A flag refused before any run leaves no output folder behind.
#[test]
fn validate_with_a_refused_flag_leaves_no_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let o = pour(&[
        "validate",
        "tilt",
        "--quick",
        "--spacings-mm",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--spacings-mm"));
    assert!(!out.exists(), "the folder was made");
    // A spacing the cup cannot hold, and a tilt flag given to another case, are named.
    for args in [
        ["tilt", "--spacings-mm", "1000"],
        ["hydrostatic", "--angles-deg", "30"],
    ] {
        let mut all = vec!["validate"];
        all.extend(args);
        all.extend(["--quick", "--out", out.to_str().unwrap()]);
        let o = pour(&all);
        assert!(!o.status.success(), "{args:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(args[1]),
            "{args:?}"
        );
        assert!(!out.exists(), "{args:?}: the folder was made");
    }
}

#[test]
fn validate_rejects_an_unknown_case() {
    let o = pour(&["validate", "tsunami"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("dam-break"));
}

#[test]
fn run_accepts_the_water_preset_and_rejects_unknown_ones() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cube");
    let o = pour(&[
        "run",
        "cube",
        "--preset",
        "water",
        "--particles",
        "150",
        "--duration",
        "0.2",
        "--fps",
        "5",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scene"]["liquid"]["preset"], "water");
    assert!(
        summary["run"]["solver"]["density_iterations_total"]
            .as_u64()
            .unwrap()
            > 0
    );
    let o = pour(&["run", "cube", "--preset", "honey"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("water"));
}

#[test]
fn water_runs_are_the_same_for_any_thread_count() {
    for preset in ["water", "water-wcsph"] {
        same_for_any_thread_count(preset);
    }
}

fn same_for_any_thread_count(preset: &str) {
    let dir = tempfile::tempdir().unwrap();
    let mut frames = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(threads);
        let o = pour(&[
            "--threads",
            threads,
            "run",
            "glass",
            "--preset",
            preset,
            "--particles",
            "300",
            "--duration",
            "0.3",
            "--fps",
            "10",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut files: Vec<_> = std::fs::read_dir(out.join("particles"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        assert!(!files.is_empty());
        frames.push(
            files
                .iter()
                .map(|f| std::fs::read(f).unwrap())
                .collect::<Vec<_>>(),
        );
    }
    assert!(
        frames[0] == frames[1],
        "the particle files differ between 1 and 2 threads"
    );
}

#[test]
fn a_closed_standard_output_is_not_a_panic() {
    // `pour validate ... | head -0`: the reader is gone before the first line.
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_pour"))
        .args([
            "validate",
            "dam-break",
            "--quick",
            "--no-paper",
            "--no-wcsph",
        ])
        .arg("--out")
        .arg(dir.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the pour binary runs");
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(o.status.success(), "{stderr}");
    assert!(dir.path().join("dam-break.json").exists());
}
