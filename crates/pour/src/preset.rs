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
    /// The liquid's sound speed is √K ≈ 1.22 m/s: it is very compressible (SPEC §1).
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

/// The named liquid presets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// Song et al. 2012 / Müller 2003: WCSPH with P = K(ρ − ρ0), K = 1.5.
    #[default]
    Paper,
}

impl Preset {
    /// The preset's name.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
        }
    }
}
