//! Liquid presets: every parameter of a liquid model in one place, with where it comes
//! from. The README's parameter table is this file.

use crate::math::Real;
use serde::{Deserialize, Serialize};

/// How the pressure force pairs the two particles' pressures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PressureForm {
    /// Müller 2003 eq. (10): −Σ m_j (P_i + P_j)/(2 ρ_j) ∇W. Symmetric, so it conserves
    /// momentum. The default.
    #[default]
    MullerSymmetric,
    /// The paper's printed eq. (6): −Σ m_j (P_i − P_j)/(2 ρ_i) ∇W. Kept to show what
    /// the printed form does; it is not symmetric and a uniform pressure exerts no force.
    PaperDifference,
}

/// The `paper` preset: Müller, Charypar & Gross 2003 with the values of Song et al. 2012.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PaperParams {
    /// Particle mass m (kg). Paper §3.2: 0.02.
    pub particle_mass_kg: Real,
    /// Rest density ρ0 (kg/m³). Paper §3.2: 1000.
    pub rest_density_kg_m3: Real,
    /// Gas stiffness K of P = K(ρ − ρ0) (Pa·m³/kg = m²/s²). Paper §3.2: 1.5.
    /// The liquid's sound speed is √K ≈ 1.22 m/s: it is very compressible (see the README).
    pub gas_stiffness: Real,
    /// Support radius h (m). Not in the paper; Müller 2003 uses 0.0457 m for m = 0.02 kg.
    /// At the rest spacing (m/ρ0)^⅓ = 0.0271 m a cubic lattice then has 18 neighbours
    /// and a poly6 density of 968 kg/m³, 3 % below ρ0, so a block starts nearly at rest.
    pub support_radius_m: Real,
    /// Dynamic viscosity μ (Pa·s). Not in the paper; Müller 2003 uses 3.5 for water at
    /// this scale (a numerical, not a physical, viscosity: it damps the soft liquid).
    pub viscosity_pa_s: Real,
    /// Surface-tension coefficient σ (N/m) of Müller's colour-field model (§3.3). Not in
    /// the paper; Müller 2003 uses 0.0728, water's value.
    pub surface_tension_n_m: Real,
    /// Threshold on |∇c| (1/m) above which a particle is at the surface. Müller 2003: 7.065.
    pub surface_threshold_per_m: Real,
    /// Gravity (m/s²), along −z. Paper §3.2: 9.8.
    pub gravity_m_s2: Real,
    /// Penalty stiffness of the walls (1/s²). Paper eq. (8): 30000.
    pub boundary_stiffness: Real,
    /// Penalty damping of the walls (1/s). Paper eq. (8): 128.
    pub boundary_damping: Real,
    /// Largest time step (m/s). Not in the paper. The wall spring has ω = √30000 ≈ 173/s;
    /// leapfrog is stable for ωΔt < 2 (Δt < 11.5 ms) and the damping for 128·Δt < 2;
    /// 4 ms keeps ωΔt ≈ 0.7, so a wall contact is resolved by ~9 steps per period.
    pub max_time_step_s: Real,
    /// Courant number λ of Δt ≤ λ h / (c + |v|max) and Δt ≤ λ √(h / |a|max).
    pub courant_number: Real,
    /// Which form of the pressure force.
    pub pressure_form: PressureForm,
}

impl Default for PaperParams {
    fn default() -> Self {
        Self {
            particle_mass_kg: 0.02,
            rest_density_kg_m3: 1000.0,
            gas_stiffness: 1.5,
            support_radius_m: 0.0457,
            viscosity_pa_s: 3.5,
            surface_tension_n_m: 0.0728,
            surface_threshold_per_m: 7.065,
            gravity_m_s2: 9.8,
            boundary_stiffness: 30000.0,
            boundary_damping: 128.0,
            max_time_step_s: 0.004,
            courant_number: 0.4,
            pressure_form: PressureForm::MullerSymmetric,
        }
    }
}

impl PaperParams {
    /// These parameters for particles at rest spacing `spacing_m` (m), everything tied
    /// to the particle size scaled by k = spacing_m / (the rest spacing now):
    ///
    /// - the mass ρ0 s³, the support radius and the surface threshold (|∇c| ∝ 1/h) at
    ///   their ratio to the spacing;
    /// - the walls' penalty, so that they hold the same number of layers: a liquid
    ///   column of n layers presses its floor layer with n g, and the penalty reaches
    ///   at most stiffness × (r_fixed + r_liquid) ∝ k, with n ∝ 1/k for a given
    ///   depth, so the stiffness goes as 1/k², the damping as 1/k (the same damping
    ///   ratio) and the largest time step as k (the same ωΔt). Unscaled at 4 mm
    ///   particles (k = 0.14) the penalty holds about 12 g: a drinking cup leaks.
    ///
    /// The liquid's gas stiffness, viscosity and surface tension are the paper's.
    pub fn at_spacing(self, spacing_m: Real) -> Self {
        let k = spacing_m / self.rest_spacing_m();
        Self {
            particle_mass_kg: self.rest_density_kg_m3 * spacing_m.powi(3),
            support_radius_m: self.support_radius_m * k,
            surface_threshold_per_m: self.surface_threshold_per_m / k,
            boundary_stiffness: self.boundary_stiffness / (k * k),
            boundary_damping: self.boundary_damping / k,
            max_time_step_s: self.max_time_step_s * k,
            ..self
        }
    }

    /// Rest spacing (m/ρ0)^⅓ of the particles (m).
    pub fn rest_spacing_m(&self) -> Real {
        (self.particle_mass_kg / self.rest_density_kg_m3).cbrt()
    }

    /// Radius of a liquid particle for collisions: half the rest spacing (m).
    pub fn particle_radius_m(&self) -> Real {
        0.5 * self.rest_spacing_m()
    }

    /// Speed of sound √K of the equation of state (m/s).
    pub fn sound_speed_m_s(&self) -> Real {
        self.gas_stiffness.max(0.0).sqrt()
    }

    /// The largest time step that the wall spring and damping allow (s): leapfrog on
    /// a'' = −k d − c d' is stable for Δt < 2/√k and Δt < 2/c.
    pub fn boundary_stability_limit_s(&self) -> Real {
        (2.0 / self.boundary_stiffness.sqrt()).min(2.0 / self.boundary_damping.max(1e-9))
    }
}

/// Which pressure solver a physical preset runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PressureSolver {
    /// DFSPH, Bender & Koschier 2015/2017: a constant-density and a divergence-free
    /// solve each step ([`crate::solver::dfsph_bender2015`]). The default.
    #[default]
    Dfsph,
    /// Weakly compressible SPH with the Tait equation of state, Becker & Teschner 2007
    /// ([`crate::solver::tait_becker2007`]): explicit, no iterations, a step limited by
    /// the speed of sound.
    Tait,
}

/// How DFSPH keeps the fluid pairs its solves iterate over (the results are the same to
/// the bit; memory and speed differ).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PairStorage {
    /// Each pair with its kernel gradient, 16 bytes: no kernel evaluation in the
    /// solves' iterations (about 30 pairs per particle: 490 MB at a million). The
    /// default.
    #[default]
    Gradients,
    /// Each pair as its neighbour's index, 4 bytes, the gradient recomputed from the
    /// positions in every pass (as SPlisHSPlasH keeps its neighbour lists).
    Indices,
}

impl PairStorage {
    /// Its name in scene files: `gradients` or `indices`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Gradients => "gradients",
            Self::Indices => "indices",
        }
    }
}

impl std::str::FromStr for PairStorage {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        [Self::Gradients, Self::Indices]
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| format!("expected gradients or indices, not {s:?}"))
    }
}

/// The parameters of the physical presets (`water`, `wine`, `water-wcsph`): a liquid
/// with physical material constants, Akinci et al. 2012 boundaries and Akinci et al.
/// 2013 surface tension, whose pressure comes from DFSPH (Bender & Koschier 2015/2017,
/// the default, hence the name) or from the Tait equation (Becker & Teschner 2007).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DfsphParams {
    /// Particle spacing s (m): the edge of the cube a particle stands for. The mass is
    /// ρ0·s³ and the support radius of the cubic spline 2·s. Default 0.02 m, so the
    /// 2000-particle built-in scenes look much as with the `paper` preset (16 litres).
    pub particle_spacing_m: Real,
    /// Rest density ρ0 (kg/m³).
    pub rest_density_kg_m3: Real,
    /// Kinematic viscosity ν (m²/s), by the explicit Laplacian of Morris et al. 1997.
    pub kinematic_viscosity_m2_s: Real,
    /// XSPH velocity smoothing ε (Monaghan 1989; dimensionless, 0 for none): a numerical
    /// damping of particle noise, not a material property. Default 0.05: at particle
    /// sizes of millimetres to centimetres water's physical viscosity damps nothing in
    /// seconds (L²/ν is hours), and without it a tank at rest keeps the slosh of its first
    /// rearrangement (v_rms ≈ 6 cm/s after 1 s in a 10 cm tank; 0.05 brings it below
    /// 1 cm/s).
    pub xsph_coefficient: Real,
    /// Surface tension σ (N/m), by the cohesion and curvature forces of Akinci 2013.
    pub surface_tension_n_m: Real,
    /// Gravity (m/s²), along −z.
    pub gravity_m_s2: Real,
    /// Largest allowed average density error of the constant-density solve, as a
    /// fraction of ρ0 (Bender & Koschier 2017 §4.3: 0.01 %–0.1 %). Default 0.001 (0.1 %).
    pub max_density_error: Real,
    /// Largest allowed average density change per step of the divergence-free solve,
    /// mean |Dρ/Dt|·Δt/ρ0, as a fraction (Bender & Koschier 2017 §4.2, SPlisHSPlasH's
    /// `maxErrorV` = 0.1 %). Default 0.001 (0.1 % per step).
    pub max_divergence_error: Real,
    /// Fewest iterations of the constant-density solve. Default 2 (SPlisHSPlasH's).
    pub min_iterations: u32,
    /// Fewest iterations of the divergence-free solve. Default 2. SPlisHSPlasH's
    /// divergence loop runs at least once (`m_iterationsV < 1`); with 1 here a glass
    /// filled at rest with 4 mm water let a particle fall into a gap at 0.155 m/s
    /// (0.065 m/s with 2), for 3 % fewer instructions a step and no wall time measured
    /// beyond the noise (docs/validation.md).
    pub min_divergence_iterations: u32,
    /// Most iterations of the constant-density solve (the divergence-free solve has at
    /// most half as many, at least 1). Default 100.
    pub max_iterations: u32,
    /// Courant number λ of Δt ≤ λ · s / |v|max (Bender & Koschier 2017 §4.4: 0.4).
    pub courant_number: Real,
    /// Slowest speed (m/s) the CFL condition assumes ([`Self::cfl_step_s`]), so that the
    /// step shrinks with the particles even where the liquid is at rest. Default
    /// 2√0.1 ≈ 0.632 m/s, so that the step at rest is SPlisHSPlasH's: its CFL step is
    /// cflFactor · 0.4 · d / v with cflFactor = 0.5 and v at least √0.1 m/s
    /// (`Simulation::updateTimeStepSizeCFL`), half of λ = 0.4 over the same floor; 0
    /// for none. Measured (docs/validation.md): with the floor at √0.1 m/s, a box of
    /// water filled at rest with 4 mm particles (steps of 5 ms) kept jets of 1.8 m/s and
    /// particles at 1.64 ρ0; at 2√0.1 m/s (2.53 ms) its first rearrangement peaks at
    /// 0.59 m/s and fades, the densest particle at 1.03 ρ0. Without a floor a cup at
    /// rest at 2 mm blew up within 0.06 s.
    pub min_cfl_speed_m_s: Real,
    /// Largest time step (s). Default 5 ms.
    pub max_time_step_s: Real,
    /// Smallest time step (s): the CFL step is not taken below it. Default 10 µs.
    pub min_time_step_s: Real,
    /// The pressure solver. Default DFSPH; `tait` for `water-wcsph`.
    pub pressure_solver: PressureSolver,
    /// Speed of sound c (m/s) of the Tait equation (`tait` only). Becker & Teschner 2007
    /// §4: density varies by η ≈ (v_max/c)², so c = 10 v_max keeps it near 1 %. Default
    /// 40 m/s: ten times the speed of liquid that fell 0.8 m (√(2g·0.8) ≈ 4 m/s), the
    /// highest drop of the built-in scenes. Real water's 1480 m/s would need steps 37×
    /// shorter for no visible difference.
    pub sound_speed_m_s: Real,
    /// Exponent γ of the Tait equation p = B((ρ/ρ0)^γ − 1), B = ρ0 c²/γ (`tait` only).
    /// Becker & Teschner 2007 (after Monaghan 1994): 7.
    pub tait_exponent: Real,
    /// How DFSPH stores the fluid pairs for its solves ([`PairStorage`]): `gradients`
    /// (the default, faster) or `indices` (a quarter of the pairs' memory; at a million
    /// particles 342 MiB in all against 688, for about twice the time). Memory and speed
    /// only: the results are the same to the bit.
    pub pair_storage: PairStorage,
}

impl DfsphParams {
    /// Water at 20 °C: ρ0 = 998.2 kg/m³, ν = 1.004·10⁻⁶ m²/s, σ = 0.0728 N/m (CRC
    /// Handbook of Chemistry and Physics, 97th ed., 6-3 and 6-184).
    pub fn water() -> Self {
        Self {
            particle_spacing_m: 0.02,
            rest_density_kg_m3: 998.2,
            kinematic_viscosity_m2_s: 1.004e-6,
            xsph_coefficient: 0.05,
            surface_tension_n_m: 0.0728,
            gravity_m_s2: 9.81,
            max_density_error: 0.001,
            max_divergence_error: 0.001,
            min_iterations: 2,
            min_divergence_iterations: 2,
            max_iterations: 100,
            courant_number: 0.4,
            min_cfl_speed_m_s: 0.632_455_5,
            max_time_step_s: 0.005,
            min_time_step_s: 1.0e-5,
            pressure_solver: PressureSolver::Dfsph,
            sound_speed_m_s: 40.0,
            tait_exponent: 7.0,
            pair_storage: PairStorage::Gradients,
        }
    }

    /// Water at 20 °C as [`Self::water`], with the Tait equation of state instead of
    /// DFSPH (Becker & Teschner 2007): the `water-wcsph` preset. XSPH smooths the
    /// velocities once per step, and the explicit Tait step (Δt ≈ 0.4 s/c) is about 25
    /// times shorter than DFSPH's at these sizes, so its ε is 0.05/25 = 0.002 for the
    /// same smoothing per second; with 0.05 the dam-break front is slowed by a third of
    /// its lead over the experiment and the column drains late (measured, see
    /// `docs/validation.md`).
    pub fn water_wcsph() -> Self {
        Self {
            pressure_solver: PressureSolver::Tait,
            xsph_coefficient: 0.002,
            ..Self::water()
        }
    }

    /// A dry red wine (about 12.5 % ethanol by volume) at 20 °C, approximate values:
    /// ρ0 ≈ 990 kg/m³ (wine densities are 0.990–0.996 g/cm³), ν ≈ 1.5·10⁻⁶ m²/s
    /// (water–ethanol mixtures of this strength have μ ≈ 1.5 mPa·s), σ ≈ 0.05 N/m
    /// (water–ethanol at 10–15 % ethanol: 0.047–0.052 N/m; Vazquez et al. 1995,
    /// J. Chem. Eng. Data 40, 611). Approximate: wines differ.
    pub fn wine() -> Self {
        Self {
            rest_density_kg_m3: 990.0,
            kinematic_viscosity_m2_s: 1.5e-6,
            surface_tension_n_m: 0.05,
            ..Self::water()
        }
    }

    /// Particle mass ρ0·s³ (kg).
    pub fn particle_mass_kg(&self) -> Real {
        self.rest_density_kg_m3 * self.particle_spacing_m.powi(3)
    }

    /// Support radius h = 2·s of the cubic spline (m).
    pub fn support_radius_m(&self) -> Real {
        2.0 * self.particle_spacing_m
    }

    /// The largest step surface tension allows (s): the capillary condition of
    /// Brackbill, Kothe & Zemach 1992 ("A continuum method for modeling surface
    /// tension", J. Comput. Phys. 100), Δt < √(ρ0 Δx³ / (2π σ)), with Δx the particle
    /// spacing and a factor ½: a capillary wave of the particles' own length must be
    /// resolved in time. Infinite without surface tension. Measured in a cup of
    /// `water` at rest: at 3 mm (limit 3.85 ms) 5 ms steps pumped the liquid up (bulk
    /// density 1.36 ρ0 and 7 cm/s after 1 s) while 4 ms steps settled (1.005 ρ0,
    /// 1 cm/s); at 4 mm the limit is 5.9 ms, above the presets' 5 ms.
    pub fn capillary_time_step_s(&self) -> f64 {
        let sigma = self.surface_tension_n_m as f64;
        if sigma <= 0.0 {
            return f64::INFINITY;
        }
        let s = self.particle_spacing_m as f64;
        0.5 * (self.rest_density_kg_m3 as f64 * s * s * s / (2.0 * std::f64::consts::PI * sigma))
            .sqrt()
    }

    /// The CFL step (s) of Bender & Koschier 2017 §4.4 with a floor speed that gives
    /// SPlisHSPlasH's step at rest, Δt = λ s / max(|v|max, v_min)
    /// ([`Self::min_cfl_speed_m_s`]), then within the limits of
    /// [`Self::adaptive_step_s`]. (SPlisHSPlasH also adds the step's acceleration to the
    /// speed, |v + aΔt|; left out so that runs whose steps the floor does not bind,
    /// 8 mm particles and coarser, keep their steps exactly.)
    pub fn cfl_step_s(&self, max_speed_m_s: Real) -> Real {
        let speed = max_speed_m_s.max(self.min_cfl_speed_m_s).max(1.0e-9);
        self.adaptive_step_s(self.courant_number * self.particle_spacing_m / speed)
    }

    /// The adaptive step (s) for a step `courant_s` (s) that the liquid's speed allows:
    /// within the capillary limit, then within [`Self::min_time_step_s`] and
    /// [`Self::max_time_step_s`].
    pub fn adaptive_step_s(&self, courant_s: Real) -> Real {
        courant_s
            .min(self.capillary_time_step_s() as Real)
            .clamp(self.min_time_step_s, self.max_time_step_s)
    }
}

impl Default for DfsphParams {
    fn default() -> Self {
        Self::water()
    }
}

/// A liquid model with its parameters: which solver runs and with what.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum LiquidModel {
    /// The `paper` preset's weakly compressible SPH (Müller 2003, penalty walls).
    Paper(PaperParams),
    /// DFSPH (Bender & Koschier 2015/2017), or Tait WCSPH with its passes, with the
    /// solids' density maps (Koschier & Bender 2017) as walls.
    Dfsph(DfsphParams),
}

impl LiquidModel {
    /// Rest spacing of the particles (m).
    pub fn rest_spacing_m(&self) -> Real {
        match self {
            LiquidModel::Paper(p) => p.rest_spacing_m(),
            LiquidModel::Dfsph(p) => p.particle_spacing_m,
        }
    }

    /// Radius of a liquid particle: half the rest spacing (m).
    pub fn particle_radius_m(&self) -> Real {
        0.5 * self.rest_spacing_m()
    }

    /// Particle mass (kg).
    pub fn particle_mass_kg(&self) -> Real {
        match self {
            LiquidModel::Paper(p) => p.particle_mass_kg,
            LiquidModel::Dfsph(p) => p.particle_mass_kg(),
        }
    }

    /// Rest density ρ0 (kg/m³).
    pub fn rest_density_kg_m3(&self) -> Real {
        match self {
            LiquidModel::Paper(p) => p.rest_density_kg_m3,
            LiquidModel::Dfsph(p) => p.rest_density_kg_m3,
        }
    }

    /// Support radius of the kernels (m).
    pub fn support_radius_m(&self) -> Real {
        match self {
            LiquidModel::Paper(p) => p.support_radius_m,
            LiquidModel::Dfsph(p) => p.support_radius_m(),
        }
    }

    /// Gravity (m/s², along −z).
    pub fn gravity_m_s2(&self) -> Real {
        match self {
            LiquidModel::Paper(p) => p.gravity_m_s2,
            LiquidModel::Dfsph(p) => p.gravity_m_s2,
        }
    }

    /// The `paper` parameters, if this is the paper model.
    pub fn paper(&self) -> Option<&PaperParams> {
        match self {
            LiquidModel::Paper(p) => Some(p),
            LiquidModel::Dfsph(_) => None,
        }
    }

    /// The DFSPH parameters, if this is a DFSPH model.
    pub fn dfsph(&self) -> Option<&DfsphParams> {
        match self {
            LiquidModel::Dfsph(p) => Some(p),
            LiquidModel::Paper(_) => None,
        }
    }
}

/// The named liquid presets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// Song et al. 2012 / Müller 2003: WCSPH with P = K(ρ − ρ0), K = 1.5.
    #[default]
    Paper,
    /// Water at 20 °C, incompressible (DFSPH): [`DfsphParams::water`].
    Water,
    /// Red wine, incompressible (DFSPH), approximate constants: [`DfsphParams::wine`].
    Wine,
    /// Water at 20 °C, weakly compressible (Tait equation, Becker & Teschner 2007):
    /// [`DfsphParams::water_wcsph`].
    WaterWcsph,
}

impl Preset {
    /// Every preset, in the order of the README's table.
    pub const ALL: [Preset; 4] = [
        Preset::Paper,
        Preset::Water,
        Preset::Wine,
        Preset::WaterWcsph,
    ];

    /// The preset's name.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Water => "water",
            Preset::Wine => "wine",
            Preset::WaterWcsph => "water-wcsph",
        }
    }

    /// The preset by name.
    pub fn from_name(name: &str) -> Option<Preset> {
        Preset::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The preset's parameters, no override applied.
    pub fn defaults(self) -> LiquidModel {
        match self {
            Preset::Paper => LiquidModel::Paper(PaperParams::default()),
            Preset::Water => LiquidModel::Dfsph(DfsphParams::water()),
            Preset::Wine => LiquidModel::Dfsph(DfsphParams::wine()),
            Preset::WaterWcsph => LiquidModel::Dfsph(DfsphParams::water_wcsph()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At rest the CFL step follows the particles' size, λ s / v_min, SPlisHSPlasH's
    /// 0.5 · 0.4 s / √0.1 (2.53 ms at 4 mm), and keeps the 5 ms cap where that is
    /// longer; above v_min the speed sets it; v_min = 0 gives the old λ s / |v|max.
    #[test]
    fn the_cfl_step_shrinks_with_the_particles_at_rest() {
        let at = |spacing: Real| DfsphParams {
            particle_spacing_m: spacing,
            surface_tension_n_m: 0.0,
            ..DfsphParams::water()
        };
        let rest = |p: &DfsphParams| p.cfl_step_s(0.0);
        assert!((rest(&at(0.004)) - 0.5 * 0.4 * 0.004 / 0.1f32.sqrt()).abs() < 1e-7);
        assert!((rest(&at(0.002)) * 2.0 - rest(&at(0.004))).abs() < 1e-7);
        assert_eq!(rest(&at(0.008)), 0.005);
        let p = at(0.002);
        assert!((p.cfl_step_s(1.0) - 0.4 * 0.002).abs() < 1e-7);
        let none = DfsphParams {
            min_cfl_speed_m_s: 0.0,
            ..p
        };
        assert_eq!(none.cfl_step_s(0.0), 0.005);
        assert!((none.cfl_step_s(0.5) - 0.4 * 0.002 / 0.5).abs() < 1e-7);
    }
}
