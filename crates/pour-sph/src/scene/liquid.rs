//! `[liquid.params]`: the chosen preset's parameters with the file's overrides, every
//! field checked against that preset.

use super::validate::Checker;
use crate::math::Real;
use crate::preset::{DfsphParams, LiquidModel, PaperParams, Preset};
use crate::{Error, Result};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// The preset's parameters with `overrides` applied; unknown fields and bad values are
/// errors naming the file and the field.
pub(super) fn resolve_params(
    c: &Checker,
    preset: Preset,
    overrides: Option<&toml::Table>,
) -> Result<LiquidModel> {
    let model = match preset.defaults() {
        LiquidModel::Paper(p) => LiquidModel::Paper(paper_params(c, preset, p, overrides)?),
        LiquidModel::Dfsph(p) => {
            let p = overlay(c, preset, &p, overrides)?;
            check_dfsph(c, &p)?;
            LiquidModel::Dfsph(p)
        }
    };
    Ok(model)
}

/// The `paper` parameters: `defaults` with `overrides`. `particle_spacing_m`, a field
/// of the DFSPH presets, is taken here too: the paper's model at that rest spacing
/// ([`PaperParams::at_spacing`], mass, support radius and walls scaled), then the other
/// fields given, as given.
fn paper_params(
    c: &Checker,
    preset: Preset,
    defaults: PaperParams,
    overrides: Option<&toml::Table>,
) -> Result<PaperParams> {
    const SPACING: &str = "particle_spacing_m";
    let Some(spacing) = overrides.and_then(|o| o.get(SPACING)) else {
        return overlay(c, preset, &defaults, overrides);
    };
    let field = format!("liquid.params.{SPACING}");
    let s = match spacing {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(x) => *x as f64,
        other => {
            return Err(c.err(
                &field,
                format!("expected a number (m), found {}", other.type_str()),
            ));
        }
    };
    let s = c.range(&field, s as Real, 1.0e-4, 1.0, "m")?;
    let mut rest = overrides.cloned().unwrap_or_default();
    rest.remove(SPACING);
    if rest.contains_key("particle_mass_kg") {
        return Err(c.err(
            &field,
            "give the particle mass or the spacing, not both: the spacing sets the mass ρ0 s³",
        ));
    }
    let given = overlay(c, preset, &defaults, Some(&rest))?;
    overlay(c, preset, &given.at_spacing(s), Some(&rest))
}

/// `defaults` with the fields of `overrides` replaced.
fn overlay<T: Serialize + DeserializeOwned>(
    c: &Checker,
    preset: Preset,
    defaults: &T,
    overrides: Option<&toml::Table>,
) -> Result<T> {
    let mut table = toml::Table::try_from(defaults)
        .map_err(|e| c.err("liquid.params", format!("internal: {e}")))?;
    if let Some(o) = overrides {
        for (key, value) in o {
            if !table.contains_key(key) {
                let known: Vec<&str> = table.keys().map(String::as_str).collect();
                return Err(c.err(
                    &format!("liquid.params.{key}"),
                    format!(
                        "not a parameter of the `{}` preset: expected one of {}",
                        preset.name(),
                        known.join(", ")
                    ),
                ));
            }
            table.insert(key.clone(), value.clone());
        }
    }
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let path = e.path().to_string();
        let field = if path.is_empty() || path == "." {
            "liquid.params".to_string()
        } else {
            format!("liquid.params.{path}")
        };
        Error::invalid(
            c.file,
            field,
            super::de::humanise(e.inner().message().trim_end()),
        )
    })
}

fn check_dfsph(c: &Checker, p: &DfsphParams) -> Result<()> {
    let f = |name: &str| format!("liquid.params.{name}");
    c.range(
        &f("particle_spacing_m"),
        p.particle_spacing_m,
        1.0e-4,
        1.0,
        "m",
    )?;
    c.range(
        &f("rest_density_kg_m3"),
        p.rest_density_kg_m3,
        1.0,
        1.0e5,
        "kg/m³",
    )?;
    c.range(
        &f("kinematic_viscosity_m2_s"),
        p.kinematic_viscosity_m2_s,
        0.0,
        1.0,
        "m²/s",
    )?;
    c.range(&f("xsph_coefficient"), p.xsph_coefficient, 0.0, 1.0, "")?;
    c.range(
        &f("surface_tension_n_m"),
        p.surface_tension_n_m,
        0.0,
        10.0,
        "N/m",
    )?;
    c.range(&f("gravity_m_s2"), p.gravity_m_s2, 0.0, 1.0e3, "m/s²")?;
    c.range(
        &f("max_density_error"),
        p.max_density_error,
        1.0e-6,
        0.1,
        "(a fraction of the rest density)",
    )?;
    c.range(
        &f("max_divergence_error"),
        p.max_divergence_error,
        1.0e-6,
        0.1,
        "(a fraction of the rest density per step)",
    )?;
    c.range(&f("min_iterations"), p.min_iterations, 0.0, 1000.0, "")?;
    c.range(
        &f("max_iterations"),
        p.max_iterations,
        p.min_iterations.max(1) as f64,
        10_000.0,
        "(at least min_iterations and 1)",
    )?;
    c.range(
        &f("min_divergence_iterations"),
        p.min_divergence_iterations,
        0.0,
        ((p.max_iterations / 2).max(1)) as f64,
        "(at most the divergence-free solve's limit, max_iterations / 2)",
    )?;
    c.positive(&f("courant_number"), p.courant_number, 1.0, "")?;
    c.range(
        &f("min_cfl_speed_m_s"),
        p.min_cfl_speed_m_s,
        0.0,
        100.0,
        "m/s (0 for none)",
    )?;
    c.positive(&f("sound_speed_m_s"), p.sound_speed_m_s, 1.0e4, "m/s")?;
    c.range(&f("tait_exponent"), p.tait_exponent, 1.0, 20.0, "")?;
    c.positive(&f("max_time_step_s"), p.max_time_step_s, 0.1, "s")?;
    c.positive(
        &f("min_time_step_s"),
        p.min_time_step_s,
        p.max_time_step_s as f64,
        "s (at most max_time_step_s)",
    )?;
    Ok(())
}
