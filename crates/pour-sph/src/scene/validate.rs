//! From a [`RawScene`] to a checked [`Scene`]: defaults, overrides, and every check that
//! a run needs, each failing with the file, the field and what is expected.

use super::counts::raw_count;
use super::raw::{RawColour, RawScene, RawSource, RawVessel};
use super::{FixedParticles, Liquid, Overrides, Scene, SolidSpec, Source};
use crate::boundary::Domain;
use crate::emitter::{StreamEmitter, StreamSpec};
use crate::math::{Aabb, Real, Vec3};
use crate::preset::{LiquidModel, PaperParams, PressureSolver};
use crate::solid::Solid;
use crate::vessel::{Vessel, VesselShape};
use crate::{Error, Result};

/// A fixed time step that needs more steps than this for the run is refused: it would
/// take days, and is almost always a typo.
pub const MAX_FIXED_STEPS: f64 = 1.0e7;

/// More particles than this are refused (memory and sense).
pub const MAX_PARTICLES: usize = 50_000_000;

pub(super) struct Checker<'a> {
    pub(super) file: &'a str,
}

impl Checker<'_> {
    pub(super) fn err(&self, field: &str, message: impl Into<String>) -> Error {
        Error::invalid(self.file, field, message)
    }

    /// A finite value in `[lo, hi]`. A bound is met within f32 rounding, so that the
    /// documented bounds can be entered (`1e-4` as f32 is 9.99999975e-5).
    pub(super) fn range<T: Into<f64> + Copy>(
        &self,
        field: &str,
        v: T,
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> Result<T> {
        let x: f64 = v.into();
        if !x.is_finite() || x < lo - slack(lo) || x > hi + slack(hi) {
            return Err(self.err(
                field,
                format!(
                    "{} is out of range: expected a value from {} to {} {unit}",
                    user_number(x),
                    rounded(lo),
                    rounded(hi)
                ),
            ));
        }
        Ok(v)
    }

    /// A finite value `> 0` and `≤ hi`.
    pub(super) fn positive<T: Into<f64> + Copy>(
        &self,
        field: &str,
        v: T,
        hi: f64,
        unit: &str,
    ) -> Result<T> {
        let x: f64 = v.into();
        if !x.is_finite() || x <= 0.0 || x > hi + slack(hi) {
            return Err(self.err(
                field,
                format!(
                    "{} is not allowed: expected a value above 0 and at most {} {unit}",
                    user_number(x),
                    rounded(hi)
                ),
            ));
        }
        Ok(v)
    }

    pub(super) fn vec(&self, field: &str, v: [f32; 3], limit: f64) -> Result<Vec3> {
        for (k, c) in v.iter().enumerate() {
            self.range(&format!("{field}[{k}]"), *c, -limit, limit, "m")?;
        }
        Ok(Vec3::from(v))
    }

    pub(super) fn required<T>(&self, field: &str, v: Option<T>, what: &str) -> Result<T> {
        v.ok_or_else(|| self.err(field, format!("missing: expected {what}")))
    }
}

/// How far past a bound an f32 value may lie from rounding alone.
fn slack(bound: f64) -> f64 {
    bound.abs() * 1.2e-7
}

/// A value as the user wrote it: an f32 read from a file prints as its shortest form
/// (`0.03`, not 0.029999999329447746).
pub fn user_number(x: f64) -> String {
    let f = x as f32;
    let user_f32 = f as f64 == x && f.is_finite();
    // Beyond these Rust writes every digit (1e300 as 301 of them, found in review).
    if x.is_finite() && x != 0.0 && !(1.0e-6..1.0e16).contains(&x.abs()) {
        if user_f32 {
            format!("{f:e}")
        } else {
            format!("{x:e}")
        }
    } else if user_f32 {
        format!("{f}")
    } else {
        format!("{x}")
    }
}

/// `total` particles shared among sources that ask for `raw` (summing to `raw_total`)
/// in proportion, the last taking the remainder.
fn shared(raw: &[usize], raw_total: usize, total: usize) -> Vec<usize> {
    let mut assigned = 0usize;
    raw.iter()
        .enumerate()
        .map(|(k, &n)| {
            let count = if k + 1 == raw.len() {
                total.saturating_sub(assigned)
            } else {
                ((n as f64 / raw_total.max(1) as f64) * total as f64).round() as usize
            };
            assigned += count;
            count
        })
        .collect()
}

/// A computed bound to four significant digits (`0.05429`, `10000`).
pub fn rounded(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    if !(1.0e-6..1.0e16).contains(&x.abs()) {
        return format!("{x:.3e}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Fills in defaults, applies `overrides`, and checks everything.
pub fn resolve(
    raw: RawScene,
    file: &str,
    dir: Option<&std::path::Path>,
    overrides: &Overrides,
) -> Result<Scene> {
    resolve_with(raw, file, dir, &[], overrides)
}

/// [`resolve`] with meshes already read (by their resolved paths) taken as they are.
pub(super) fn resolve_with(
    raw: RawScene,
    file: &str,
    dir: Option<&std::path::Path>,
    preloaded: &[(String, std::sync::Arc<crate::solid::MeshSolid>)],
    overrides: &Overrides,
) -> Result<Scene> {
    let c = Checker { file };
    let preset = overrides.preset.or(raw.liquid.preset).unwrap_or_default();
    let params = super::liquid::resolve_params(&c, preset, raw.liquid.params.as_ref())?;
    if let LiquidModel::Paper(p) = &params {
        check_params(&c, p)?;
    }
    let spacing = params.rest_spacing_m();

    // A value from the command line is blamed on its flag.
    let cli = Checker {
        file: "<command line>",
    };
    let (dc, dfield) = match overrides.duration_s {
        Some(_) => (&cli, "--duration"),
        None => (&c, "duration_s"),
    };
    let duration_s = dc.positive(
        dfield,
        overrides.duration_s.or(raw.duration_s).unwrap_or(5.0),
        86_400.0,
        "s",
    )?;
    let (fc, ffield) = match overrides.fps {
        Some(_) => (&cli, "--fps"),
        None => (&c, "fps"),
    };
    let fps = fc.positive(
        ffield,
        overrides.fps.or(raw.fps).unwrap_or(25.0),
        1000.0,
        "frames per second",
    )?;
    // Both checks need both values: the one given as an override is blamed (found in
    // review: `--duration 86400` was reported as the scene file's `fps`).
    let blame = |preferred: (Option<f64>, &'static str),
                 other: (Option<f64>, &'static str),
                 file_field: &'static str| {
        if preferred.0.is_some() {
            (&cli, preferred.1)
        } else if other.0.is_some() {
            (&cli, other.1)
        } else {
            (&c, file_field)
        }
    };
    let (duration_flag, fps_flag) = (
        (overrides.duration_s, "--duration"),
        (overrides.fps, "--fps"),
    );
    let (d_text, f_text) = (user_number(duration_s), user_number(fps));
    if duration_s * fps < 1.0 - 1e-6 {
        let (checker, field) = blame(duration_flag, fps_flag, "duration_s");
        return Err(checker.err(
            field,
            format!(
                "{d_text} s at {f_text} frames per second is less than one frame: expected a duration of at least 1/fps = {} s",
                rounded(1.0 / fps)
            ),
        ));
    }
    if duration_s * fps > 1.0e6 {
        let (checker, field) = blame(duration_flag, fps_flag, "fps");
        return Err(checker.err(
            field,
            format!(
                "{d_text} s at {f_text} frames per second is {} frames, too many: the duration × fps must be at most 1000000",
                rounded(duration_s * fps)
            ),
        ));
    }
    let neighbors = overrides.neighbors.or(raw.neighbors).unwrap_or_default();

    // The lining of every solid that does not set its own: the `[vessel]` table's, or
    // the paper's scaled to the liquid's particles.
    let scaled_lining = FixedParticles::scaled_to(params.particle_radius_m());
    let vessel = match &raw.vessel {
        Some(rv) => Some(resolve_vessel(&c, "vessel", rv, &params, scaled_lining)?),
        None => None,
    };
    let fixed_particles = vessel.map_or(scaled_lining, |(_, f)| f);
    // The vessel in its own frame (standing on the origin), placed where it stands.
    let placed = vessel.map(|(v, _)| {
        (
            Vessel {
                position_m: Vec3::ZERO,
                ..v
            },
            crate::solid::Pose::at(v.position_m),
        )
    });
    let mut solids = super::solids::resolve_solids(
        &c,
        &raw.solid,
        placed.as_ref(),
        (&params, fixed_particles),
        dir,
        preloaded,
    )?;
    if !solids.iter().any(|s| s.container) {
        return Err(c.err(
            "vessel",
            "missing: expected a [vessel] table or a [[solid]] that holds liquid",
        ));
    }
    let built = solids
        .iter()
        .map(SolidSpec::build)
        .collect::<Result<Vec<_>>>()?;

    let time_step_s = match (raw.time_step_s, &params) {
        (Some(dt), LiquidModel::Paper(params)) => {
            let max_dt = params
                .boundary_stability_limit_s()
                .min(params.max_time_step_s / params.courant_number * 2.0);
            Some(c.positive("time_step_s", dt, max_dt as f64, &format!(
            "s: a step above {max_dt:.5} s is not stable for the wall stiffness {} /s² and damping {} /s (leapfrog needs Δt < 2/√stiff and Δt < 2/damp)",
            params.boundary_stiffness, params.boundary_damping))?)
        }
        (Some(dt), LiquidModel::Dfsph(params)) => Some(match params.pressure_solver {
            PressureSolver::Dfsph => {
                let max_dt = (params.max_time_step_s as f64).min(params.capillary_time_step_s());
                c.positive("time_step_s", dt, max_dt, &format!(
                    "s (at most liquid.params.max_time_step_s and the capillary limit ½√(ρ0 s³/(2πσ)) = {max_dt:.6} s of the surface tension)"))?
            }
            PressureSolver::Tait => {
                // The Courant limit of the explicit Tait step: sound crosses at most one
                // particle spacing per step.
                let max_dt = (params.particle_spacing_m / params.sound_speed_m_s)
                    .min(params.max_time_step_s)
                    .min(params.capillary_time_step_s() as Real);
                c.positive("time_step_s", dt, max_dt as f64, &format!(
                    "s: the Tait equation is explicit, so a step must be below spacing / sound speed and the capillary limit of the surface tension: {max_dt:.6} s"))?
            }
        }),
        (None, _) => None,
    };

    let colour = match &raw.liquid.colour {
        None => ("water".to_string(), WATER),
        Some(RawColour::Named(n)) => match n.as_str() {
            "water" => (n.clone(), WATER),
            "red-wine" => (n.clone(), RED_WINE),
            _ => {
                return Err(c.err(
                    "liquid.colour",
                    format!("unknown colour `{n}`: expected `red-wine`, `water` or [r, g, b]"),
                ));
            }
        },
        Some(RawColour::Rgb(rgb)) => {
            for (k, v) in rgb.iter().enumerate() {
                c.range(&format!("liquid.colour[{k}]"), *v, 0.0, 1.0, "(linear RGB)")?;
            }
            ("custom".to_string(), *rgb)
        }
    };

    if raw.source.is_empty() {
        return Err(c.err(
            "source",
            "missing: expected at least one [[source]] table (kind = \"block\" or \"stream\")",
        ));
    }
    let mut raw_counts = Vec::with_capacity(raw.source.len());
    for (k, src) in raw.source.iter().enumerate() {
        let n = raw_count(&c, k, src, &built, spacing)?;
        let written_zero = matches!(
            src,
            RawSource::Block { count: Some(0), .. } | RawSource::Stream { count: Some(0), .. }
        );
        if written_zero {
            return Err(c.err(
                &format!("source[{k}].count"),
                "zero particles: expected at least 1 (leave the source out instead)",
            ));
        }
        if n > MAX_PARTICLES {
            return Err(c.err(
                &format!("source[{k}].count"),
                format!("{n} particles: expected at most {MAX_PARTICLES}"),
            ));
        }
        raw_counts.push(n);
    }
    // Each count is at most MAX_PARTICLES and there are few sources: no overflow.
    let raw_total: usize = raw_counts.iter().sum();
    let counts = match overrides.particles {
        Some(total) => shared(&raw_counts, raw_total, total),
        None => raw_counts.clone(),
    };
    // Found in review: `--particles 1` with two sources left the second with none,
    // which only the built scene's check refused, naming `source[1].count`.
    if let Some(total) = overrides.particles
        && total > 0
        && let Some(k) = counts.iter().position(|&n| n == 0)
    {
        // A source's share rounds to one from about half a particle of it on; the rounding
        // of the others decides the rest, a few totals further.
        let from = raw_counts
            .iter()
            .map(|&n| (0.5 * raw_total as f64 / n.max(1) as f64).ceil() as usize)
            .fold(raw_counts.len(), usize::max);
        let enough = (from..from + 64 * raw_counts.len())
            .find(|&t| shared(&raw_counts, raw_total, t).iter().all(|&n| n > 0))
            .unwrap_or(raw_total);
        return Err(c.err(
            "--particles",
            format!(
                "{total} shared among the scene's {} sources in proportion to their counts leaves source[{k}] with none: expected at least {enough}",
                raw.source.len()
            ),
        ));
    }
    let mut sources = Vec::new();
    for (k, (s, &count)) in raw.source.iter().zip(&counts).enumerate() {
        sources.push(resolve_source(&c, k, s, count, spacing)?);
    }
    for (k, s) in sources.iter().enumerate() {
        if let Source::Stream(spec) = s
            && spec.start_s as f64 >= duration_s
        {
            return Err(c.err(
                &format!("source[{k}].start_s"),
                format!(
                    "{} s is not before the end of the run ({} s): the stream would never open",
                    user_number(spec.start_s as f64),
                    user_number(duration_s)
                ),
            ));
        }
    }
    if let Some(dt) = time_step_s {
        // In the user's decimal value of the step, not its f32 rounding.
        let dt_user = user_number(dt as f64).parse::<f64>().unwrap_or(dt as f64);
        let steps = (duration_s / dt_user).ceil();
        if steps > MAX_FIXED_STEPS {
            return Err(c.err(
                "time_step_s",
                format!(
                    "{} s over {} s is {steps:.0} steps, more than {MAX_FIXED_STEPS:.0}: choose a larger step, or leave it out for the adaptive one",
                    user_number(dt as f64),
                    user_number(duration_s)
                ),
            ));
        }
        // A fixed step does not shorten for a fast solid, as the adaptive one does: a
        // wall that moves more than half a particle spacing a step jumps over the
        // liquid next to it.
        for (solid, built) in solids.iter().zip(&built) {
            let speed = built.max_speed_m_s(duration_s);
            if speed as f64 * dt_user > 0.5 * spacing as f64 {
                return Err(c.err(
                    "time_step_s",
                    format!(
                        "{} s: solid `{}` moves at up to {} m/s, {} mm a step, more than half the particle spacing ({} mm): choose a step below {} s, or leave it out for the adaptive one",
                        user_number(dt as f64),
                        solid.name,
                        user_number(speed as f64),
                        user_number(speed as f64 * dt_user * 1e3),
                        user_number(spacing as f64 * 1e3),
                        user_number(0.5 * spacing as f64 / speed as f64),
                    ),
                ));
            }
        }
    }
    let total = sources.iter().map(Source::count).sum::<usize>();
    let count_field = if overrides.particles.is_some() {
        "--particles"
    } else {
        "source.count"
    };
    if total == 0 {
        return Err(c.err(count_field, "zero particles: expected at least 1"));
    }
    // DFSPH's stored pairs hold a neighbour's index in 23 bits.
    let (max_particles, solver) = match &params {
        LiquidModel::Paper(_) => (MAX_PARTICLES, "paper"),
        LiquidModel::Dfsph(_) => (
            MAX_PARTICLES.min(crate::solver::dfsph_bender2015::MAX_PARTICLES),
            "DFSPH and Tait",
        ),
    };
    if total > max_particles {
        return Err(c.err(
            count_field,
            format!("{total} particles: expected at most {max_particles} for the {solver} solver"),
        ));
    }

    let domain = resolve_domain(&c, &raw, &built, duration_s, &sources, spacing)?;
    for (k, s) in sources.iter().enumerate() {
        check_source_placement(&c, k, s, &built, &domain, &params)?;
    }
    solids.extend(super::solids::domain_solids(&domain));

    let name = raw.name.clone().unwrap_or_else(|| "scene".to_string());
    let name_ok = !name.is_empty()
        && name != "."
        && name != ".."
        && name
            .chars()
            .all(|ch| ch.is_ascii_alphanumeric() || "-_.".contains(ch));
    if !name_ok {
        return Err(c.err(
            "name",
            format!("`{name}`: expected a non-empty name of letters, digits, `-`, `_` and `.` (it names the output folder)"),
        ));
    }
    let camera = check_camera(&c, raw.camera)?;

    Ok(Scene {
        name,
        description: raw.description.unwrap_or_default(),
        duration_s,
        fps,
        neighbors,
        time_step_s,
        liquid: Liquid {
            preset,
            colour_name: colour.0,
            colour_rgb: colour.1,
            params,
        },
        solids,
        fixed_particles,
        domain,
        sources,
        camera,
    })
}

/// The camera's values, checked: sizes 16 to 8192 pixels, field of view 1° to 170°,
/// finite positions.
fn check_camera(c: &Checker, camera: super::CameraConfig) -> Result<super::CameraConfig> {
    for (field, px) in [
        ("camera.width_px", camera.width_px),
        ("camera.height_px", camera.height_px),
    ] {
        if let Some(px) = px {
            c.range(field, px as f64, 16.0, 8192.0, "pixels")?;
        }
    }
    if let Some(fov) = camera.fov_deg {
        c.range("camera.fov_deg", fov, 1.0, 170.0, "degrees")?;
    }
    for (field, v) in [
        ("camera.position_m", camera.position_m),
        ("camera.target_m", camera.target_m),
    ] {
        if let Some(v) = v {
            c.vec(field, v.to_array(), 1.0e4)?;
        }
    }
    if let (Some(a), Some(b)) = (camera.position_m, camera.target_m)
        && a.distance(b) < 1e-3
    {
        return Err(c.err(
            "camera.target_m",
            "the camera looks at its own position: expected a target apart from position_m",
        ));
    }
    Ok(camera)
}

/// Linear RGB of water: pale blue-green.
pub const WATER: [f32; 3] = [0.55, 0.75, 0.85];
/// Linear RGB of red wine: deep red.
pub const RED_WINE: [f32; 3] = [0.35, 0.02, 0.06];

fn check_params(c: &Checker, p: &PaperParams) -> Result<()> {
    let f = |name: &str| format!("liquid.params.{name}");
    c.positive(&f("particle_mass_kg"), p.particle_mass_kg, 1.0e3, "kg")?;
    c.positive(
        &f("rest_density_kg_m3"),
        p.rest_density_kg_m3,
        1.0e5,
        "kg/m³",
    )?;
    c.range(&f("gas_stiffness"), p.gas_stiffness, 0.0, 1.0e6, "m²/s²")?;
    let s = p.rest_spacing_m() as f64;
    c.range(
        &f("support_radius_m"),
        p.support_radius_m,
        1.2 * s,
        4.0 * s,
        &format!("m (between 1.2 and 4 rest spacings; the rest spacing (m/ρ0)^⅓ is {s:.4} m)"),
    )?;
    c.range(&f("viscosity_pa_s"), p.viscosity_pa_s, 0.0, 1.0e4, "Pa·s")?;
    c.range(
        &f("surface_tension_n_m"),
        p.surface_tension_n_m,
        0.0,
        1.0e3,
        "N/m",
    )?;
    c.range(
        &f("surface_threshold_per_m"),
        p.surface_threshold_per_m,
        0.0,
        1.0e6,
        "1/m",
    )?;
    c.range(&f("gravity_m_s2"), p.gravity_m_s2, 0.0, 1.0e3, "m/s²")?;
    c.positive(
        &f("boundary_stiffness"),
        p.boundary_stiffness,
        1.0e9,
        "1/s²",
    )?;
    c.range(
        &f("boundary_damping"),
        p.boundary_damping,
        0.0,
        1.0e6,
        "1/s",
    )?;
    c.positive(&f("courant_number"), p.courant_number, 1.0, "")?;
    let limit = p.boundary_stability_limit_s() as f64;
    c.positive(
        &f("max_time_step_s"),
        p.max_time_step_s,
        limit,
        &format!("s: above {limit:.5} s leapfrog is unstable for the wall stiffness and damping"),
    )?;
    Ok(())
}

pub(super) fn resolve_vessel(
    c: &Checker,
    prefix: &str,
    v: &RawVessel,
    p: &LiquidModel,
    default_lining: FixedParticles,
) -> Result<(Vessel, FixedParticles)> {
    let shape_name = c.required(
        &format!("{prefix}.shape"),
        v.shape.as_deref(),
        "`glass`, `bowl`, `cube` or `trapezoid`",
    )?;
    let min = 2.0 * p.rest_spacing_m() as f64;
    let unit = format!("m (a vessel must be at least two particle spacings, {min:.4} m, across)");
    let dim = |field: &str, x: Option<f32>| -> Result<f32> {
        let x = c.required(
            &format!("{prefix}.{field}"),
            x,
            &format!("the {field} of a {shape_name}"),
        )?;
        c.range(&format!("{prefix}.{field}"), x, min, 100.0, &unit)
    };
    let unexpected = |fields: &[(&str, bool)]| -> Result<()> {
        for (name, present) in fields {
            if *present {
                return Err(c.err(
                    &format!("{prefix}.{name}"),
                    format!("not a dimension of a {shape_name}"),
                ));
            }
        }
        Ok(())
    };
    let shape = match shape_name {
        "glass" => {
            unexpected(&[
                ("width_m", v.width_m.is_some()),
                ("bottom_width_m", v.bottom_width_m.is_some()),
                ("top_width_m", v.top_width_m.is_some()),
            ])?;
            let radius_m = dim("radius_m", v.radius_m)?;
            let height_m = dim("height_m", v.height_m)?;
            if height_m < radius_m {
                return Err(c.err(&format!("{prefix}.height_m"), format!("{height_m} m is less than the radius {radius_m} m: a glass is at least as deep as its hemispherical bottom (use shape = \"bowl\")")));
            }
            VesselShape::Glass { radius_m, height_m }
        }
        "bowl" => {
            unexpected(&[
                ("height_m", v.height_m.is_some()),
                ("width_m", v.width_m.is_some()),
                ("bottom_width_m", v.bottom_width_m.is_some()),
                ("top_width_m", v.top_width_m.is_some()),
            ])?;
            VesselShape::Bowl {
                radius_m: dim("radius_m", v.radius_m)?,
            }
        }
        "cube" => {
            unexpected(&[
                ("radius_m", v.radius_m.is_some()),
                ("bottom_width_m", v.bottom_width_m.is_some()),
                ("top_width_m", v.top_width_m.is_some()),
            ])?;
            let width_m = dim("width_m", v.width_m)?;
            let height_m = match v.height_m {
                Some(h) => c.range(&format!("{prefix}.height_m"), h, min, 100.0, &unit)?,
                None => width_m,
            };
            VesselShape::Cube { width_m, height_m }
        }
        "trapezoid" => {
            unexpected(&[
                ("radius_m", v.radius_m.is_some()),
                ("width_m", v.width_m.is_some()),
            ])?;
            let bottom_width_m = dim("bottom_width_m", v.bottom_width_m)?;
            let top_width_m = dim("top_width_m", v.top_width_m)?;
            if top_width_m < bottom_width_m {
                return Err(c.err(
                    &format!("{prefix}.top_width_m"),
                    format!("{top_width_m} m is less than the bottom width {bottom_width_m} m: the trapezoid vessel is an inverted frustum, wider at the top"),
                ));
            }
            VesselShape::Trapezoid {
                bottom_width_m,
                top_width_m,
                height_m: dim("height_m", v.height_m)?,
            }
        }
        other => {
            return Err(c.err(
                &format!("{prefix}.shape"),
                format!("unknown shape `{other}`: expected `glass`, `bowl`, `cube` or `trapezoid`"),
            ));
        }
    };
    let lining = resolve_lining(
        c,
        prefix,
        (v.fixed_particle_spacing_m, v.fixed_particle_radius_m),
        default_lining,
        p,
    )?;
    let t = v.wall_thickness_m.unwrap_or(0.03);
    // Neither boundary needs a wall as thick as its reach: density maps have no
    // lining, and the penalty walls take only the fixed particles on the liquid's side
    // of the wall (`PenaltyBoundary::acceleration`). A wall thinner than a quarter
    // spacing could be stepped through.
    let min_t = 0.25 * p.rest_spacing_m() as f64;
    c.range(
        &format!("{prefix}.wall_thickness_m"),
        t,
        min_t,
        10.0,
        &format!(
            "m (at least a quarter of the particle spacing, {}, so that no step goes through it)",
            rounded(min_t)
        ),
    )?;
    let position_m = c.vec(
        &format!("{prefix}.position_m"),
        v.position_m.unwrap_or([0.0; 3]),
        1.0e4,
    )?;
    Ok((
        Vessel {
            shape,
            position_m,
            wall_thickness_m: t,
        },
        lining,
    ))
}

/// The fixed-particle lining of `prefix` (a vessel or a solid) from its fields
/// `fixed_particle_spacing_m` and `fixed_particle_radius_m` (`given`), each defaulting
/// to `default`'s, checked against the liquid `p`.
pub(super) fn resolve_lining(
    c: &Checker,
    prefix: &str,
    given: (Option<f32>, Option<f32>),
    default: FixedParticles,
    p: &LiquidModel,
) -> Result<FixedParticles> {
    let radius = c.positive(
        &format!("{prefix}.fixed_particle_radius_m"),
        given.1.unwrap_or(default.radius_m),
        1.0,
        "m",
    )?;
    let spacing = given.0.unwrap_or(default.spacing_m);
    c.range(&format!("{prefix}.fixed_particle_spacing_m"), spacing, (0.25 * radius) as f64, (2.0 * radius) as f64, &format!(
        "m (from a quarter of the fixed-particle radius {radius} m, so the lining stays a sensible size, to twice it, so that it has no holes)"))?;
    c.range(
        &format!("{prefix}.fixed_particle_radius_m"),
        radius,
        (0.25 * p.particle_radius_m()) as f64,
        1.0,
        "m (at least a quarter of a liquid particle's radius)",
    )?;
    let liquid_r = p.particle_radius_m();
    if radius + liquid_r <= spacing * 0.75 {
        return Err(c.err(&format!("{prefix}.fixed_particle_spacing_m"), "the lining would let particles through: spacing must be below 4/3 of fixed radius + particle radius"));
    }
    Ok(FixedParticles {
        spacing_m: spacing,
        radius_m: radius,
    })
}

fn resolve_source(
    c: &Checker,
    k: usize,
    s: &RawSource,
    count: usize,
    spacing: Real,
) -> Result<Source> {
    let f = |name: &str| format!("source[{k}].{name}");
    Ok(match s {
        RawSource::Block {
            center_m,
            spacing_m,
            velocity_m_s,
            ..
        } => {
            let sp = spacing_m.unwrap_or(spacing);
            c.range(
                &f("spacing_m"),
                sp,
                0.5 * spacing as f64,
                4.0 * spacing as f64,
                &format!("m (from half to four rest spacings; the rest spacing is {spacing:.4} m)"),
            )?;
            Source::Block {
                center_m: c.vec(&f("center_m"), *center_m, 1.0e4)?,
                count,
                spacing_m: sp,
                velocity_m_s: {
                    let v = velocity_m_s.unwrap_or([0.0; 3]);
                    for (i, x) in v.iter().enumerate() {
                        c.range(
                            &format!("{}[{i}]", f("velocity_m_s")),
                            *x,
                            -100.0,
                            100.0,
                            "m/s",
                        )?;
                    }
                    Vec3::from(v)
                },
            }
        }
        RawSource::Stream {
            position_m,
            direction,
            speed_m_s,
            radius_m,
            rate_per_s,
            start_s,
            ..
        } => {
            let dir = Vec3::from(direction.unwrap_or([0.0, 0.0, -1.0]));
            if !dir.is_finite() || dir.length() < 1e-6 {
                return Err(c.err(&f("direction"), "expected a non-zero vector"));
            }
            let speed = c.positive(&f("speed_m_s"), *speed_m_s, 100.0, "m/s")?;
            let radius = c.positive(&f("radius_m"), *radius_m, 10.0, "m")?;
            let start = c.range(&f("start_s"), start_s.unwrap_or(0.0), 0.0, 86_400.0, "s")?;
            let spec = StreamSpec {
                position_m: c.vec(&f("position_m"), *position_m, 1.0e4)?,
                direction: dir.normalize(),
                speed_m_s: speed,
                radius_m: radius,
                rate_per_s: *rate_per_s,
                start_s: start,
                count,
            };
            if let Some(rate) = rate_per_s {
                let natural_spec = StreamSpec {
                    rate_per_s: None,
                    ..spec
                };
                let natural = StreamEmitter::new(natural_spec, spacing).natural_rate();
                c.positive(&f("rate_per_s"), *rate, natural, &format!(
                    "particles/s: a jet of radius {radius} m at {speed} m/s delivers at most {natural:.1} particles/s without putting particles on top of each other"))?;
            }
            Source::Stream(spec)
        }
        RawSource::Fill { solid, .. } => Source::Fill {
            solid: solid.clone(),
            count,
        },
    })
}

/// Every place a source puts particles, roughly: for a block its lattice box, for a stream
/// its nozzle disc.
fn source_bounds(s: &Source) -> Option<Aabb> {
    Some(match *s {
        Source::Block {
            center_m,
            count,
            spacing_m,
            ..
        } => {
            let n = (count as f64).cbrt().ceil() as f32;
            Aabb {
                min: center_m,
                max: center_m,
            }
            .padded(0.5 * n * spacing_m + spacing_m)
        }
        Source::Stream(StreamSpec {
            position_m,
            radius_m,
            ..
        }) => Aabb {
            min: position_m,
            max: position_m,
        }
        .padded(radius_m + 0.05),
        // Inside a container, whose box the domain holds anyway.
        Source::Fill { .. } => return None,
    })
}

/// The domain: around the containers (as they move over the run) and the sources,
/// 2.5 times the containers' half-width from their centre (at least 0.5 m) and 0.5 m
/// above everything; its floor is the lowest solid's bottom.
fn resolve_domain(
    c: &Checker,
    raw: &RawScene,
    solids: &[Solid],
    duration_s: f64,
    sources: &[Source],
    spacing: Real,
) -> Result<Domain> {
    let mut around = Aabb::EMPTY;
    for s in solids {
        if let Some(b) = super::solids::swept_bounds(s, duration_s) {
            around = around.union(b);
        }
    }
    let centre = around.center();
    let outer_half = 0.5 * around.size().x.max(around.size().y);
    let default_half = (2.5 * outer_half).max(0.5);
    let half = match raw.domain.half_width_m {
        Some(h) => c.range(
            "domain.half_width_m",
            h,
            outer_half as f64 + 2.0 * spacing as f64,
            1.0e3,
            "m (the side walls must clear the containers)",
        )?,
        None => default_half,
    };
    let mut top = around.max.z + 0.5;
    for b in sources.iter().filter_map(source_bounds) {
        top = top.max(b.max.z + 0.5);
    }
    let floor = around.min.z;
    let height = match raw.domain.height_m {
        Some(h) => c.positive("domain.height_m", h, 1.0e3, "m")?,
        None => top - floor,
    };
    let bounds = Aabb {
        min: Vec3::new(centre.x - half, centre.y - half, floor),
        max: Vec3::new(centre.x + half, centre.y + half, floor + height),
    };
    let cells = (bounds.size() / spacing).ceil();
    if (cells.x as f64) * (cells.y as f64) * (cells.z as f64) > crate::neighbors::MAX_CELLS as f64 {
        return Err(c.err("domain", "the domain (set by the solids, the sources and [domain]) is too large for the particle size: it would need more than 2^27 grid cells"));
    }
    Ok(Domain { bounds })
}

/// The distance from `x` to the nearest solid's material at time 0 (m).
fn solid_distance_at_start(solids: &[Solid], x: Vec3) -> Real {
    solids
        .iter()
        .map(|s| s.shape.material_sdf(s.state_at(0.0).pose.to_local(x)))
        .fold(Real::INFINITY, Real::min)
}

fn check_source_placement(
    c: &Checker,
    k: usize,
    s: &Source,
    solids: &[Solid],
    domain: &Domain,
    p: &LiquidModel,
) -> Result<()> {
    let inner = domain.bounds.padded(-p.particle_radius_m());
    match s {
        Source::Block {
            center_m,
            count,
            spacing_m,
            ..
        } => {
            for x in crate::emitter::block_positions(*center_m, *count, *spacing_m) {
                if solid_distance_at_start(solids, x) < p.particle_radius_m() {
                    return Err(c.err(&format!("source[{k}].center_m"), format!(
                        "the block puts a particle at {x:?}, in or touching a solid: move it clear of the walls")));
                }
                if !inner.contains(x) {
                    return Err(c.err(
                        &format!("source[{k}].center_m"),
                        format!(
                            "the block puts a particle at {x:?}, outside the domain {:?}..{:?}",
                            domain.bounds.min, domain.bounds.max
                        ),
                    ));
                }
            }
        }
        Source::Stream(spec) => {
            let emitter = StreamEmitter::new(*spec, p.rest_spacing_m());
            for x in emitter.disc_points() {
                if solid_distance_at_start(solids, x) < p.particle_radius_m() || !inner.contains(x)
                {
                    return Err(c.err(
                        &format!("source[{k}].position_m"),
                        format!("the nozzle's disc reaches {x:?}, in or touching a solid or outside the domain: move the nozzle or make radius_m smaller"),
                    ));
                }
            }
        }
        // Placed in the cavity clear of the walls by construction.
        Source::Fill { .. } => {}
    }
    Ok(())
}
