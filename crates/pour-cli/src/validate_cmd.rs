//! `pour validate CASE --out DIR`: runs a validation case of [`pour_sph::validation`],
//! writes its figures to `DIR/<case>.json` and a plot to `DIR/<case>.png`.

use crate::plot::{PALETTE, Panel, Series, Style, write_png};
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use pour_sph::preset::{LiquidModel, Preset};
use pour_sph::validation::{dam_break, fill, hydrostatic, tilt};
use std::path::{Path, PathBuf};

/// The validation cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Case {
    /// Collapse of a water column against Martin & Moyce 1952.
    DamBreak,
    /// A tank at rest: pressure against depth, density error, settling time.
    Hydrostatic,
    /// A known volume in each vessel: fill height against the geometry.
    Fill,
    /// A cup of water tilted to 30°, 45° and 60° and held: the volume it keeps against
    /// the geometry.
    Tilt,
}

impl Case {
    fn name(self) -> &'static str {
        match self {
            Case::DamBreak => "dam-break",
            Case::Hydrostatic => "hydrostatic",
            Case::Fill => "fill",
            Case::Tilt => "tilt",
        }
    }
}

/// Arguments of `pour validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// The case: `dam-break`, `hydrostatic`, `fill` or `tilt`.
    pub case: Case,
    /// Output folder for `<case>.json` and `<case>.png`.
    #[arg(long, default_value = "validation")]
    pub out: PathBuf,
    /// Small, fast versions (coarse resolution, short runs), as the tests run them.
    #[arg(long)]
    pub quick: bool,
    /// Leave out the `paper` preset's runs.
    #[arg(long)]
    pub no_paper: bool,
    /// Leave out the `water-wcsph` preset's runs (Tait WCSPH: explicit, so many short
    /// steps).
    #[arg(long)]
    pub no_wcsph: bool,
    /// Particle spacings of the tilt runs (mm, comma-separated): each angle runs at each,
    /// and three or more give the volume extrapolated to zero spacing. Default 4,3
    /// (quick: 6).
    #[arg(long, value_delimiter = ',')]
    pub spacings_mm: Option<Vec<f32>>,
    /// Tilt angles (degrees, comma-separated; default 30,45,60, quick: 45).
    #[arg(long, value_delimiter = ',')]
    pub angles_deg: Option<Vec<f64>>,
    /// Tilt: keep the `water` preset's surface tension (0.0728 N/m). Without it (the
    /// default) the liquid has no capillarity, which is what the geometric answer
    /// assumes; with it the water also stands in a meniscus over the lip.
    #[arg(long)]
    pub surface_tension: bool,
    /// Tilt: the time to tilt the cup to its angle (s; default 4, quick 0.8). A slow
    /// tilt comes closer to the static geometry; after a quick one the momentum of the
    /// pour over the lip carries the pool on below the crest.
    #[arg(long)]
    pub tilt_s: Option<f64>,
    /// Tilt: start with the cup full (to 1.5 spacings below its rim) at every angle,
    /// instead of with 25 % more than its geometry keeps at the angle. A full cup tilted
    /// far pours out most of itself, and the stream's momentum then carries the pool
    /// below the crest.
    #[arg(long)]
    pub full_cup: bool,
    /// Tilt: the longest hold at each angle (s; default 45, quick 1.2) while waiting for
    /// the liquid to rest.
    #[arg(long)]
    pub max_hold_s: Option<f64>,
    /// Print nothing.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `pour validate`.
pub fn run(args: &ValidateArgs) -> Result<()> {
    if !matches!(args.case, Case::Tilt) {
        let tilt_only = [
            ("--spacings-mm", args.spacings_mm.is_some()),
            ("--angles-deg", args.angles_deg.is_some()),
            ("--surface-tension", args.surface_tension),
            ("--tilt-s", args.tilt_s.is_some()),
            ("--full-cup", args.full_cup),
            ("--max-hold-s", args.max_hold_s.is_some()),
        ];
        if let Some((flag, _)) = tilt_only.iter().find(|(_, given)| *given) {
            anyhow::bail!(
                "{flag}: applies to `pour validate tilt` only, not to `{}`",
                args.case.name()
            );
        }
    }
    // The folder is made when the figures are written, so that flags refused on the
    // way leave none behind; one that cannot be a folder is said at once.
    if args.out.exists() && !args.out.is_dir() {
        anyhow::bail!("{}: exists and is not a folder", args.out.display());
    }
    let json = args.out.join(format!("{}.json", args.case.name()));
    let png = args.out.join(format!("{}.png", args.case.name()));
    let say = |s: String| {
        if !args.quiet {
            crate::outln!("{s}");
        }
    };
    match args.case {
        Case::DamBreak => {
            let runs = dam_break_runs(args, &say)?;
            write_json(&json, serde_json::to_string_pretty(&runs)?)?;
            plot_dam_break(&runs, &png)?;
        }
        Case::Hydrostatic => {
            let mut reports = Vec::new();
            // Quick: 20 × 20 × 10 particles of 1 cm; full: 20 × 20 × 20 of 5 mm.
            let (spacing, width, depth) = if args.quick {
                (0.01, 0.2, 0.1)
            } else {
                (0.005, 0.1, 0.1)
            };
            let mut cases = vec![("water", with_spacing(Preset::Water, spacing), width, depth)];
            if !args.no_wcsph {
                cases.push((
                    "water-wcsph",
                    with_spacing(Preset::WaterWcsph, spacing),
                    width,
                    depth,
                ));
            }
            if !args.no_paper {
                cases.push(("paper", Preset::Paper.defaults(), 0.4, 0.3));
            }
            for (name, model, width, depth) in cases {
                let r = hydrostatic::run(
                    &hydrostatic::HydrostaticConfig {
                        model,
                        width_m: width,
                        depth_m: depth,
                        duration_s: if args.quick { 0.8 } else { 2.0 },
                        settle_threshold_j_per_kg: 1.0e-4,
                    },
                    name,
                )?;
                say(format!(
                    "{name}: slope {:.1} Pa/m vs ρ0 g {:.1} ({:+.2} %; last step alone {:+.2} %; what the SPH gradient of the final arrangement needs {}), floor layer {:.1} Pa vs ρ0 g h {:.1} Pa at h = {:.4} m ({:+.2} %), interior density error mean {:.4} % max {:.4} %, settled at {:?} s",
                    r.pressure_slope_pa_per_m,
                    r.expected_slope_pa_per_m,
                    100.0 * r.pressure_slope_relative_error,
                    100.0 * r.last_step_pressure_slope_relative_error,
                    r.balance_slope_relative_error
                        .map_or("–".to_string(), |e| format!("{:+.2} %", 100.0 * e)),
                    r.floor_layer_pressure_pa,
                    r.floor_layer_expected_pa,
                    r.floor_layer_depth_m,
                    100.0 * r.floor_layer_pressure_relative_error,
                    100.0 * r.interior_mean_density_error,
                    100.0 * r.interior_max_density_error,
                    r.settle_time_s
                ));
                reports.push(r);
            }
            write_json(&json, serde_json::to_string_pretty(&reports)?)?;
            plot_hydrostatic(&reports, &png)?;
        }
        Case::Fill => {
            let mut reports = Vec::new();
            let mut presets = vec![Preset::Water];
            if !args.no_wcsph {
                presets.push(Preset::WaterWcsph);
            }
            if !args.no_paper {
                presets.push(Preset::Paper);
            }
            for preset in presets {
                let r = fill::run(&fill::FillConfig {
                    preset,
                    particles: if args.quick { 1000 } else { 2000 },
                    duration_s: if args.quick { 3.0 } else { 6.0 },
                })?;
                for v in &r.vessels {
                    say(format!(
                        "{} {}: depth {:.4} m vs {:.4} m ({:+.2} %), volume {:+.2} %",
                        preset.name(),
                        v.scene,
                        v.measured_depth_m,
                        v.geometric_depth_m,
                        100.0 * v.depth_relative_error,
                        100.0 * v.volume_relative_error
                    ));
                }
                reports.push(r);
            }
            write_json(&json, serde_json::to_string_pretty(&reports)?)?;
            plot_fill(&reports, &png)?;
        }
        Case::Tilt => {
            let mut config = if args.quick {
                tilt::TiltConfig::quick()
            } else {
                tilt::TiltConfig::full()
            };
            if let Some(mm) = &args.spacings_mm {
                // The cup is 86 mm across: coarser than 12 mm it holds a handful of
                // particles, finer than 0.5 mm some two million.
                anyhow::ensure!(
                    !mm.is_empty()
                        && mm
                            .iter()
                            .all(|&s| s.is_finite() && (0.5..=12.0).contains(&s)),
                    "--spacings-mm: expected spacings from 0.5 to 12 mm, got {mm:?}"
                );
                config.spacings_m = mm.iter().map(|&s| 1e-3 * s).collect();
            }
            if let Some(a) = &args.angles_deg {
                anyhow::ensure!(
                    !a.is_empty() && a.iter().all(|&t| t.is_finite() && t > 0.0 && t < 90.0),
                    "--angles-deg: expected angles between 0 and 90 degrees, got {a:?}"
                );
                config.angles_deg = a.clone();
            }
            if args.surface_tension {
                config.surface_tension_n_m = None;
            }
            if args.full_cup {
                config.fill_excess = None;
            }
            if let Some(t) = args.tilt_s {
                anyhow::ensure!(
                    t.is_finite() && t > 0.0,
                    "--tilt-s: expected a positive time in s, got {t}"
                );
                config.tilt_s = t;
            }
            if let Some(h) = args.max_hold_s {
                anyhow::ensure!(
                    h.is_finite() && h > 0.0,
                    "--max-hold-s: expected a positive time in s, got {h}"
                );
                config.max_hold_s = h;
                config.min_hold_s = config.min_hold_s.min(h);
            }
            let report = tilt::run(&config, &|r| {
                say(format!(
                    "tilt {}° at {:.1} mm: holds {:.1} mL, geometry {:.1} mL ({:+.2} %; above the spill level {:.1} mL, of it {:.1} mL more than a spacing above), held {:.1} s, {}, {} guard corrections, {:.0} s",
                    r.angle_deg,
                    1e3 * r.spacing_m,
                    r.held_m3 * 1e6,
                    r.geometric_m3 * 1e6,
                    100.0 * r.relative_error,
                    r.above_level_m3 * 1e6,
                    r.above_level_by_a_spacing_m3 * 1e6,
                    r.hold_s,
                    if r.at_rest {
                        "at rest".to_string()
                    } else {
                        format!("still draining {:.3} mL/s", r.final_drain_m3_per_s * 1e6)
                    },
                    r.guard_corrections,
                    r.wall_time_s
                ))
            })?;
            for a in &report.angles {
                if let (Some(x), Some(e)) = (a.extrapolated, a.extrapolated_relative_error) {
                    say(format!(
                        "tilt {}°: extrapolated to zero spacing {:.1} mL (observed order {:.2}), geometry {:.1} mL ({:+.2} %)",
                        a.angle_deg,
                        x.volume_m3 * 1e6,
                        x.order,
                        a.geometric_m3 * 1e6,
                        100.0 * e
                    ));
                }
            }
            write_json(&json, serde_json::to_string_pretty(&report)?)?;
            plot_tilt(&report, &png)?;
        }
    }
    say(format!("wrote {} and {}", json.display(), png.display()));
    Ok(())
}

/// `preset`'s parameters with particles of spacing `s` (m).
fn with_spacing(preset: Preset, s: f32) -> LiquidModel {
    dam_break::with_spacing(preset.defaults(), s)
}

fn dam_break_runs(
    args: &ValidateArgs,
    say: &dyn Fn(String),
) -> Result<Vec<dam_break::DamBreakRun>> {
    let resolutions: &[usize] = if args.quick { &[10] } else { &[10, 15, 20] };
    let duration_s = if args.quick { 0.2 } else { 0.6 };
    let mut plan: Vec<(&str, LiquidModel, usize)> = resolutions
        .iter()
        .map(|&n| ("water", Preset::Water.defaults(), n))
        .collect();
    let finest = *resolutions.last().unwrap_or(&10);
    if !args.no_wcsph {
        plan.push(("water-wcsph", Preset::WaterWcsph.defaults(), finest));
    }
    if !args.no_paper {
        plan.push(("paper", Preset::Paper.defaults(), finest));
    }
    let mut runs = Vec::new();
    for (name, model, n) in plan {
        let run = dam_break::run(
            &dam_break::DamBreakConfig {
                model,
                particles_across: n,
                thickness_particles: 4,
                duration_s,
                sample_interval_s: 0.0025,
            },
            name,
        )?;
        say(format!(
            "{name} at {n} across a: front max |error| {:.1} % (all within 10 %: {}), residual height max |error| {:.1} %, {:.1} s",
            100.0 * run.front_max_abs_relative_error,
            run.front_all_within_10_percent,
            100.0 * run.residual_max_abs_relative_error,
            run.wall_time_s
        ));
        runs.push(run);
    }
    Ok(runs)
}

fn write_json(path: &Path, text: String) -> Result<()> {
    if let Some(folder) = path.parent() {
        std::fs::create_dir_all(folder)
            .with_context(|| format!("{}: cannot create the folder", folder.display()))?;
    }
    pour_sph::io::write_atomic(path, |w| {
        use std::io::Write;
        w.write_all(text.as_bytes())?;
        w.write_all(b"\n")
    })
    .with_context(|| format!("{}: cannot write", path.display()))
}

fn plot_dam_break(runs: &[dam_break::DamBreakRun], png: &Path) -> Result<()> {
    let front = dam_break::parse_csv(dam_break::SURGE_FRONT_CSV)?;
    let eta = dam_break::parse_csv(dam_break::RESIDUAL_HEIGHT_CSV)?;
    let mut a = vec![Series {
        label: "Martin and Moyce 1952".into(),
        points: front,
        colour: PALETTE[0],
        style: Style::Points,
    }];
    let mut b = vec![Series {
        label: "Martin and Moyce 1952".into(),
        points: eta,
        colour: PALETTE[0],
        style: Style::Points,
    }];
    for (k, r) in runs.iter().enumerate() {
        let label = format!("{}, {} across a", r.preset, r.particles_across);
        let colour = PALETTE[1 + k % (PALETTE.len() - 1)];
        a.push(Series {
            label: label.clone(),
            points: r.series.iter().map(|p| (p.big_t, p.z)).collect(),
            colour,
            style: Style::Line,
        });
        b.push(Series {
            label,
            points: r.series.iter().map(|p| (p.tau, p.eta)).collect(),
            colour,
            style: Style::Line,
        });
    }
    write_png(
        &[
            Panel {
                title: "Surge front".into(),
                x_label: "T = t sqrt(2g/a)".into(),
                y_label: "Z = x/a".into(),
                x_range: (0.0, 3.5),
                y_range: (1.0, 4.5),
                series: a,
                legend_left: true,
            },
            Panel {
                title: "Residual height".into(),
                x_label: "tau = t sqrt(g/a)".into(),
                y_label: "eta = h/2a".into(),
                x_range: (0.0, 8.0),
                y_range: (0.0, 1.05),
                series: b,
                legend_left: false,
            },
        ],
        png,
    )
}

fn plot_hydrostatic(reports: &[hydrostatic::HydrostaticReport], png: &Path) -> Result<()> {
    let mut panels = Vec::new();
    for (k, r) in reports.iter().enumerate() {
        let depth_max = r.profile.iter().map(|p| p.0).fold(0.0, f64::max).max(0.01);
        let p_max = r
            .profile
            .iter()
            .map(|p| p.1)
            .fold(r.expected_slope_pa_per_m * depth_max, f64::max);
        panels.push(Panel {
            title: format!("{} at rest (time-averaged)", r.preset),
            x_label: "depth (m)".into(),
            y_label: "p (Pa)".into(),
            x_range: (0.0, depth_max * 1.05),
            y_range: (0.0, p_max * 1.1),
            series: vec![
                Series {
                    label: "particles".into(),
                    points: r.profile.clone(),
                    colour: PALETTE[1 + k],
                    style: Style::Points,
                },
                Series {
                    label: "rho0 g depth".into(),
                    points: vec![
                        (0.0, 0.0),
                        (
                            depth_max * 1.05,
                            r.expected_slope_pa_per_m * depth_max * 1.05,
                        ),
                    ],
                    colour: PALETTE[0],
                    style: Style::Line,
                },
            ],
            legend_left: true,
        });
    }
    write_png(&panels, png)
}

fn plot_fill(reports: &[fill::FillReport], png: &Path) -> Result<()> {
    let mut series = Vec::new();
    let mut top: f64 = 0.05;
    for (k, r) in reports.iter().enumerate() {
        let points: Vec<(f64, f64)> = r
            .vessels
            .iter()
            .map(|v| (v.geometric_depth_m, v.measured_depth_m))
            .collect();
        top = points.iter().fold(top, |t, p| t.max(p.0).max(p.1));
        series.push(Series {
            label: format!("{} (glass, bowl, cube, trapezoid)", r.config.preset.name()),
            points,
            colour: PALETTE[1 + k],
            style: Style::Points,
        });
    }
    let edge = top * 1.15;
    series.insert(
        0,
        Series {
            label: "geometry (y = x)".into(),
            points: vec![(0.0, 0.0), (edge, edge)],
            colour: PALETTE[0],
            style: Style::Line,
        },
    );
    write_png(
        &[Panel {
            title: "Resting fill depth".into(),
            x_label: "geometric depth (m)".into(),
            y_label: "measured (m)".into(),
            x_range: (0.0, edge),
            y_range: (0.0, edge),
            series,
            legend_left: true,
        }],
        png,
    )
}

fn plot_tilt(report: &tilt::TiltReport, png: &Path) -> Result<()> {
    let ml = |v: f64| v * 1e6;
    let top = report
        .angles
        .iter()
        .flat_map(|a| a.runs.iter().map(|r| r.held_m3).chain([a.geometric_m3]))
        .map(ml)
        .fold(10.0, f64::max)
        * 1.15;
    let mut volumes = vec![Series {
        label: "geometry: cavity below the lip's crest".into(),
        points: report
            .angles
            .iter()
            .map(|a| (a.angle_deg, ml(a.geometric_m3)))
            .collect(),
        colour: PALETTE[0],
        style: Style::Line,
    }];
    for (n, &s) in report.config.spacings_m.iter().enumerate() {
        volumes.push(Series {
            label: format!("held, {:.1} mm particles", 1e3 * s),
            points: report
                .angles
                .iter()
                .filter_map(|a| a.runs.get(n).map(|r| (a.angle_deg, ml(r.held_m3))))
                .collect(),
            colour: PALETTE[(1 + n) % PALETTE.len()],
            style: Style::Points,
        });
    }
    let extrapolated: Vec<(f64, f64)> = report
        .angles
        .iter()
        .filter_map(|a| a.extrapolated.map(|x| (a.angle_deg, ml(x.volume_m3))))
        .collect();
    if !extrapolated.is_empty() {
        volumes.push(Series {
            label: "extrapolated to zero spacing".into(),
            points: extrapolated,
            colour: PALETTE[(1 + report.config.spacings_m.len()) % PALETTE.len()],
            style: Style::Line,
        });
    }
    let mut errors = Vec::new();
    if report.config.spacings_m.len() > 1 {
        for (n, a) in report.angles.iter().enumerate() {
            let mut points: Vec<(f64, f64)> = a
                .runs
                .iter()
                .map(|r| (1e3 * r.spacing_m as f64, 100.0 * r.relative_error))
                .collect();
            points.extend(a.extrapolated_relative_error.map(|e| (0.0, 100.0 * e)));
            errors.push(Series {
                label: format!("{}°", a.angle_deg),
                points,
                colour: PALETTE[(1 + n) % PALETTE.len()],
                style: Style::Line,
            });
        }
    }
    let mut panels = vec![Panel {
        title: "Volume a tilted cup keeps".into(),
        x_label: "tilt (degrees)".into(),
        y_label: "mL".into(),
        x_range: (0.0, 90.0),
        y_range: (0.0, top),
        series: volumes,
        legend_left: false,
    }];
    if !errors.is_empty() {
        let largest = errors
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1.abs()))
            .fold(3.0, f64::max);
        let widest = report
            .config
            .spacings_m
            .iter()
            .fold(1.0f64, |w, &s| w.max(1e3 * s as f64));
        panels.push(Panel {
            title: "Held over the geometry against the spacing".into(),
            x_label: "particle spacing (mm)".into(),
            y_label: "held / geometry - 1 (%)".into(),
            x_range: (0.0, 1.1 * widest),
            y_range: (-0.2 * largest, 1.15 * largest),
            series: errors,
            legend_left: true,
        });
    }
    write_png(&panels, png)
}
