//! `[[dem.materials]]`: density and per-object contact properties, and the lookup of a
//! material by name for particles and walls.

use serde::{Deserialize, Serialize};

use crate::dem::setup::Material;
use crate::error::{check, CaseError};

/// `[[dem.materials]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSection {
    pub name: String,
    /// Density [kg/m³].
    pub density: f64,
    /// Young's modulus [Pa] (macro_micro rule).
    #[serde(default)]
    pub young: f64,
    /// Poisson's ratio (macro_micro rule).
    #[serde(default)]
    pub poisson: f64,
    /// Per-object normal stiffness [N/m] (series rule).
    #[serde(default)]
    pub kn: f64,
    /// Per-object tangential stiffness [N/m] (series rule; default kn).
    pub ks: Option<f64>,
}

/// Validate the materials and resolve them in file order.
pub fn resolve(sections: &[MaterialSection]) -> Result<Vec<Material>, CaseError> {
    if sections.is_empty() {
        return Err(CaseError::invalid(
            "dem.materials",
            "at least one material is required",
        ));
    }
    let mut materials = Vec::new();
    for (i, m) in sections.iter().enumerate() {
        let key = format!("dem.materials[{i}]");
        if sections[..i].iter().any(|o| o.name == m.name) {
            return Err(CaseError::invalid(
                format!("{key}.name"),
                format!("material `{}` is defined twice", m.name),
            ));
        }
        check::positive(&format!("{key}.density"), m.density)?;
        check::non_negative(&format!("{key}.young"), m.young)?;
        check::within(&format!("{key}.poisson"), m.poisson, 0.0, 0.5)?;
        check::non_negative(&format!("{key}.kn"), m.kn)?;
        if let Some(ks) = m.ks {
            check::non_negative(&format!("{key}.ks"), ks)?;
        }
        materials.push(Material {
            name: m.name.clone(),
            density: m.density,
            young: m.young,
            poisson: m.poisson,
            kn: m.kn,
            ks: m.ks.unwrap_or(m.kn),
        });
    }
    Ok(materials)
}

/// Finds a material by name for the object at a key, falling back to a default name
/// (`dem.particles.material`) and, with a single material, to that one.
#[derive(Debug, Clone, Copy)]
pub struct MaterialLookup<'a> {
    pub materials: &'a [Material],
    pub default: Option<&'a String>,
}

impl MaterialLookup<'_> {
    /// Index of the material `name` (or the default) for the object at `key`.
    pub fn index(&self, key: &str, name: &Option<String>) -> Result<usize, CaseError> {
        let name = name.as_ref().or(self.default);
        match name {
            None if self.materials.len() == 1 => Ok(0),
            None => Err(CaseError::invalid(
                key,
                "no material given and several materials are defined",
            )),
            Some(n) => self
                .materials
                .iter()
                .position(|m| &m.name == n)
                .ok_or_else(|| {
                    let names: Vec<_> = self.materials.iter().map(|m| m.name.as_str()).collect();
                    CaseError::invalid(
                        key,
                        format!("unknown material `{n}`; defined: {}", names.join(", ")),
                    )
                }),
        }
    }
}
