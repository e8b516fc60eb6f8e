//! `[dem.contact]`: the stiffness rule (SPEC §3.2) and the friction angles.

use serde::{Deserialize, Serialize};

use crate::dem::setup::{Material, StiffnessRule};
use crate::error::{check, CaseError};

/// Stiffness rule name (SPEC §3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StiffnessKind {
    Direct,
    MacroMicro,
    Series,
}

fn d_alpha() -> f64 {
    2.5
}
fn d_beta() -> f64 {
    2.0
}
fn d_gamma() -> f64 {
    2.65
}

/// `[dem.contact]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSection {
    /// "direct" (kn per contact), "macro_micro" (from E, ν), "series" (per-object kn).
    pub stiffness: StiffnessKind,
    /// Direct rule: normal stiffness of every contact [N/m].
    pub kn: Option<f64>,
    /// Direct rule: tangential stiffness [N/m] (default kn, SPEC §7).
    pub ks: Option<f64>,
    /// Direct rule: particle–wall normal stiffness [N/m] (default kn).
    pub kn_wall: Option<f64>,
    /// Direct rule: particle–wall tangential stiffness [N/m] (default ks).
    pub ks_wall: Option<f64>,
    /// Macro–micro constants α, β, γ (YADE source defaults 2.5, 2.0, 2.65; SPEC §3.2).
    #[serde(default = "d_alpha")]
    pub alpha: f64,
    #[serde(default = "d_beta")]
    pub beta: f64,
    #[serde(default = "d_gamma")]
    pub gamma: f64,
    /// Friction angle particle–particle [deg].
    #[serde(default)]
    pub friction_pp_deg: f64,
    /// Friction angle particle–wall [deg].
    #[serde(default)]
    pub friction_pw_deg: f64,
}

/// The resolved contact model: the stiffness rule and tan φ particle–particle and
/// particle–wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactModel {
    pub stiffness: StiffnessRule,
    pub friction_pp: f64,
    pub friction_pw: f64,
}

/// Validate `[dem.contact]` against the materials it draws on.
pub fn resolve(
    section: &ContactSection,
    materials: &[Material],
) -> Result<ContactModel, CaseError> {
    // Contact model.
    let c = section;
    let stiffness = match c.stiffness {
        StiffnessKind::Direct => {
            let kn = c.kn.ok_or_else(|| {
                CaseError::invalid("dem.contact.kn", "required by stiffness = \"direct\" (N/m)")
            })?;
            check::positive("dem.contact.kn", kn)?;
            let ks = c.ks.unwrap_or(kn);
            check::non_negative("dem.contact.ks", ks)?;
            let kn_w = c.kn_wall.unwrap_or(kn);
            check::positive("dem.contact.kn_wall", kn_w)?;
            let ks_w = c.ks_wall.unwrap_or(ks);
            check::non_negative("dem.contact.ks_wall", ks_w)?;
            StiffnessRule::Direct {
                kn_pp: kn,
                ks_pp: ks,
                kn_pw: kn_w,
                ks_pw: ks_w,
            }
        }
        StiffnessKind::MacroMicro => {
            check::positive("dem.contact.alpha", c.alpha)?;
            check::positive("dem.contact.beta", c.beta)?;
            check::positive("dem.contact.gamma", c.gamma)?;
            for (i, m) in materials.iter().enumerate() {
                check::positive(&format!("dem.materials[{i}].young"), m.young)?;
            }
            StiffnessRule::MacroMicro {
                alpha: c.alpha,
                beta: c.beta,
                gamma: c.gamma,
            }
        }
        StiffnessKind::Series => {
            for (i, m) in materials.iter().enumerate() {
                check::positive(&format!("dem.materials[{i}].kn"), m.kn)?;
            }
            StiffnessRule::Series
        }
    };
    check::within("dem.contact.friction_pp_deg", c.friction_pp_deg, 0.0, 89.9)?;
    check::within("dem.contact.friction_pw_deg", c.friction_pw_deg, 0.0, 89.9)?;
    Ok(ContactModel {
        stiffness,
        friction_pp: c.friction_pp_deg.to_radians().tan(),
        friction_pw: c.friction_pw_deg.to_radians().tan(),
    })
}
