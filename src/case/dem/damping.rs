//! `[dem.damping]`: viscous contact dashpots (SPEC §3.4) or Cundall's local damping
//! (SPEC §3.5).

use serde::{Deserialize, Serialize};

use crate::dem::setup::{DampingMass, DampingSetup, LocalDampingVelocity};
use crate::error::{check, CaseError};

/// Damping kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DampingKind {
    #[default]
    None,
    /// Normal dashpot, `ratio` = fraction of critical damping (SPEC §3.4).
    Viscous,
    /// Cundall local damping, `ratio` = α (SPEC §3.5).
    Local,
}

/// `[dem.damping]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct DampingSection {
    #[serde(default)]
    pub kind: DampingKind,
    /// Viscous: β_v (critical-damping ratio, 0..=10); local: α (0..1).
    #[serde(default)]
    pub ratio: f64,
    /// Viscous: mass in c_crit, "equivalent" or "particle".
    #[serde(default)]
    pub mass: DampingMass,
    /// Viscous: also damp the tangential motion.
    #[serde(default)]
    pub tangential: bool,
    /// Viscous: clamp the total normal force at zero (no tension).
    #[serde(default)]
    pub clamp_tension: bool,
    /// Local: velocity for the sign, "lagged" (v(t−Δt/2), SPEC §3.5, default) or
    /// "predicted" (v(t−Δt/2) + aΔt/2, YADE 2023).
    #[serde(default)]
    pub local_velocity: LocalDampingVelocity,
}

/// Validate `[dem.damping]`.
pub fn resolve(section: &DampingSection) -> Result<DampingSetup, CaseError> {
    let d = section;
    let mut damping = DampingSetup {
        viscous_mass: d.mass,
        viscous_tangential: d.tangential,
        clamp_tension: d.clamp_tension,
        local_velocity: d.local_velocity,
        ..Default::default()
    };
    match d.kind {
        DampingKind::None => {}
        DampingKind::Viscous => {
            // Ch. 6 runs an overdamped γ = 3.3; allow up to 10.
            check::within("dem.damping.ratio", d.ratio, 0.0, 10.0)?;
            damping.viscous_ratio = d.ratio;
        }
        DampingKind::Local => {
            if !(d.ratio >= 0.0 && d.ratio < 1.0) {
                return Err(CaseError::out_of_range(
                    "dem.damping.ratio",
                    d.ratio,
                    "[0, 1) for local damping",
                ));
            }
            damping.local_alpha = d.ratio;
        }
    }
    Ok(damping)
}
