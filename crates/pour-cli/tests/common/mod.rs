//! Helpers shared by the binary's integration tests.

#![allow(dead_code)] // each test file uses its own subset

use std::path::Path;
use std::process::{Command, Output};

/// Runs the `pour` binary with `args`.
pub fn pour(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pour"))
        .args(args)
        .output()
        .expect("the pour binary runs")
}

/// `pour run cube --out OUT --duration DURATION_S --fps 10`, then `extra` (such as
/// `--no-render`, `--quiet`).
pub fn run_cube(out: &Path, duration_s: &str, extra: &[&str]) -> Output {
    let out = out.to_str().expect("a UTF-8 path");
    let mut args = vec![
        "run",
        "cube",
        "--out",
        out,
        "--duration",
        duration_s,
        "--fps",
        "10",
    ];
    args.extend_from_slice(extra);
    pour(&args)
}

/// What it printed on standard error.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file under `dir` with its bytes, by path relative to `dir`, sorted.
pub fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("read_dir").flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.push((rel, std::fs::read(&p).expect("read")));
            }
        }
    }
    out.sort();
    out
}
