//! `[[dem.walls]]`: rigid walls of the scene.

use serde::{Deserialize, Serialize};

use super::materials::MaterialLookup;
use super::{finite3, v3};
use crate::dem::setup::{Wall, WallShape};
use crate::error::CaseError;

/// `[[dem.walls]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WallSection {
    /// Infinite plane through `point` with unit `normal` towards the particles.
    Plane {
        point: [f64; 3],
        normal: [f64; 3],
        material: Option<String>,
    },
    /// Solid axis-aligned box.
    Box {
        min: [f64; 3],
        max: [f64; 3],
        material: Option<String>,
    },
}

/// Validate the walls and resolve them in file order.
pub fn resolve(sections: &[WallSection], lookup: &MaterialLookup) -> Result<Vec<Wall>, CaseError> {
    // Walls.
    let mut walls = Vec::new();
    for (i, w) in sections.iter().enumerate() {
        let key = format!("dem.walls[{i}]");
        let (shape, material) = match w {
            WallSection::Plane {
                point,
                normal,
                material,
            } => {
                finite3(&format!("{key}.point"), point)?;
                finite3(&format!("{key}.normal"), normal)?;
                let n = v3(*normal);
                if !(n.norm() > 0.0) {
                    return Err(CaseError::invalid(
                        format!("{key}.normal"),
                        "must be a non-zero vector",
                    ));
                }
                (
                    WallShape::Plane {
                        point: v3(*point),
                        normal: n.normalize(),
                    },
                    material,
                )
            }
            WallSection::Box { min, max, material } => {
                finite3(&format!("{key}.min"), min)?;
                finite3(&format!("{key}.max"), max)?;
                if (0..3).any(|a| min[a] >= max[a]) {
                    return Err(CaseError::invalid(
                        format!("{key}.max"),
                        "each component must exceed `min`",
                    ));
                }
                (
                    WallShape::Box {
                        min: v3(*min),
                        max: v3(*max),
                    },
                    material,
                )
            }
        };
        let material = match material {
            Some(_) => lookup.index(&format!("{key}.material"), material)?,
            None => lookup.index(&format!("{key}.material"), &None).unwrap_or(0),
        };
        walls.push(Wall { shape, material });
    }
    Ok(walls)
}
