//! How many particles a source asks for: a block's or a stream's count, or what a
//! fill's volume or level comes to at rest spacing in its container.

use super::raw::RawSource;
use super::validate::{Checker, rounded, user_number};
use crate::Result;
use crate::math::Real;
use crate::solid::Solid;

/// The particles source `k` asks for, before `--particles` shares them out: a block's or
/// a stream's `count` (2000 if not given), or a fill's volume or level at rest spacing in
/// its container (refused when it names no container, holds less than half a particle,
/// or does not fit).
pub(super) fn raw_count(
    c: &Checker,
    k: usize,
    s: &RawSource,
    solids: &[Solid],
    spacing: Real,
) -> Result<usize> {
    Ok(match s {
        RawSource::Block { count, .. } | RawSource::Stream { count, .. } => count.unwrap_or(2000),
        RawSource::Fill {
            solid,
            volume_m3,
            volume_ml,
            level_m,
        } => {
            let f = |name: &str| format!("source[{k}].{name}");
            let Some((index, target)) = solids
                .iter()
                .enumerate()
                .find(|(_, x)| &x.name == solid && x.container)
            else {
                let names: Vec<&str> = solids
                    .iter()
                    .filter(|x| x.container)
                    .map(|x| x.name.as_str())
                    .collect();
                return Err(c.err(
                    &f("solid"),
                    format!(
                        "no container `{solid}`: the scene's containers are {}",
                        names.join(", ")
                    ),
                ));
            };
            let capacity = target.capacity();
            let volume = match (volume_m3, volume_ml, level_m) {
                (Some(v), _, _) => c.positive(
                    &f("volume_m3"),
                    *v,
                    capacity,
                    &format!(
                        "m³ (the cavity of `{solid}` holds {} m³)",
                        rounded(capacity)
                    ),
                )?,
                (_, Some(v), _) => {
                    1.0e-6
                        * c.positive(
                            &f("volume_ml"),
                            *v,
                            capacity * 1.0e6,
                            &format!(
                                "mL (the cavity of `{solid}` holds {} mL)",
                                rounded(capacity * 1.0e6)
                            ),
                        )?
                }
                (_, _, Some(level)) => {
                    let depth = target.rim_z() - target.inner_bottom_z();
                    c.positive(
                        &f("level_m"),
                        *level,
                        depth as f64,
                        &format!(
                            "m (the cavity of `{solid}` is {} m deep)",
                            rounded(depth as f64)
                        ),
                    )?;
                    // The lattice points whose cells lie below the level.
                    let pose = target.state_at(0.0).pose;
                    let top = target.inner_bottom_z() + level;
                    let n = crate::emitter::fill_positions(solids, index, usize::MAX, spacing)
                        .iter()
                        .filter(|&&x| pose.to_local(x).z + 0.5 * spacing <= top + 1e-6)
                        .count();
                    if n == 0 {
                        return Err(c.err(
                            &f("level_m"),
                            format!(
                                "{} m is below the first layer of particles ({} m thick): no particle fits under it; give a higher level or a finer liquid.params.particle_spacing_m",
                                user_number(*level as f64),
                                user_number(spacing as f64)
                            ),
                        ));
                    }
                    return Ok(n);
                }
                _ => 0.0,
            };
            let particle_m3 = (spacing as f64).powi(3);
            let n = (volume / particle_m3).round() as usize;
            if n == 0 {
                let (field, unit, scale) = if volume_m3.is_some() {
                    ("volume_m3", "m³", 1.0)
                } else {
                    ("volume_ml", "mL", 1.0e6)
                };
                return Err(c.err(
                    &f(field),
                    format!(
                        "{} {unit} is less than half a particle, which holds {} {unit} at this spacing: give at least {} {unit}, or a finer liquid.params.particle_spacing_m",
                        user_number(volume * scale),
                        user_number(particle_m3 * scale),
                        user_number(0.5 * particle_m3 * scale)
                    ),
                ));
            }
            let room = crate::emitter::fill_positions(solids, index, usize::MAX, spacing).len();
            if n > room {
                return Err(c.err(&f("solid"), format!("{n} particles at rest spacing do not fit in `{solid}`: there is room for {room} ({} mL)", rounded(room as f64 * particle_m3 * 1.0e6))));
            }
            n
        }
    })
}
