//! The six faces of an axis-aligned box: xmin, xmax, ymin, ymax, zmin, zmax.
//!
//! One type for every place that names a side of a box: the `[cfd.patches.<face>]` tables,
//! `inlet.patch`, the boundary-face blocks of the native mesh, the patches of the OpenFOAM
//! case, and the faces of a DEM `box` wall (`open`). A leaf module (it imports only
//! `error`), so the DEM and the fluid side share it. The order of [`BoxFace::ALL`] is the order of those blocks and patches (also
//! OpenFOAM's `blockMesh` patch order of the `box` template).

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::error::CaseError;

/// A face of the mesh box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoxFace {
    /// x = x_min.
    Xmin,
    /// x = x_max.
    Xmax,
    /// y = y_min.
    Ymin,
    /// y = y_max.
    Ymax,
    /// z = z_min (bottom).
    Zmin,
    /// z = z_max (top).
    Zmax,
}

impl BoxFace {
    /// All six, in the order xmin, xmax, ymin, ymax, zmin, zmax (index 0..6).
    pub const ALL: [BoxFace; 6] = [
        BoxFace::Xmin,
        BoxFace::Xmax,
        BoxFace::Ymin,
        BoxFace::Ymax,
        BoxFace::Zmin,
        BoxFace::Zmax,
    ];

    /// Position in [`BoxFace::ALL`] (0..6): 2·axis for the low face, 2·axis + 1 for the high.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The face of index `i` (0..6), if any.
    pub fn from_index(i: usize) -> Option<BoxFace> {
        BoxFace::ALL.get(i).copied()
    }

    /// The face with the outward normal along ±`axis` (0, 1, 2 for x, y, z): the high face
    /// when `high`.
    pub fn of_axis(axis: usize, high: bool) -> BoxFace {
        BoxFace::ALL[2 * axis + usize::from(high)]
    }

    /// The name used in case files and as patch name: "xmin" … "zmax".
    pub fn name(self) -> &'static str {
        match self {
            BoxFace::Xmin => "xmin",
            BoxFace::Xmax => "xmax",
            BoxFace::Ymin => "ymin",
            BoxFace::Ymax => "ymax",
            BoxFace::Zmin => "zmin",
            BoxFace::Zmax => "zmax",
        }
    }

    /// Normal axis: 0, 1, 2 for x, y, z.
    pub fn axis(self) -> usize {
        self.index() / 2
    }

    /// Whether this is the face at the upper end of its axis (xmax, ymax, zmax).
    pub fn is_high(self) -> bool {
        self.index() % 2 == 1
    }

    /// Sign of the outward normal along [`BoxFace::axis`]: −1 for the min faces, +1 for the
    /// max faces.
    pub fn sign(self) -> f64 {
        if self.is_high() {
            1.0
        } else {
            -1.0
        }
    }

    /// Outward unit normal.
    pub fn outward_normal(self) -> [f64; 3] {
        let mut n = [0.0; 3];
        n[self.axis()] = self.sign();
        n
    }

    /// The face across the box on the same axis.
    pub fn opposite(self) -> BoxFace {
        BoxFace::ALL[self.index() ^ 1]
    }

    /// The face called `name`, if any.
    pub fn from_name(name: &str) -> Option<BoxFace> {
        BoxFace::ALL.into_iter().find(|f| f.name() == name)
    }

    /// The face called `name`; otherwise a [`CaseError`] at `key` listing the allowed names.
    pub fn parse(key: &str, name: &str) -> Result<BoxFace, CaseError> {
        BoxFace::from_name(name).ok_or_else(|| {
            CaseError::invalid(
                key,
                format!(
                    "`{name}` is not a face of the mesh box; allowed: {}",
                    BoxFace::names()
                ),
            )
        })
    }

    /// "xmin, xmax, ymin, ymax, zmin, zmax".
    pub fn names() -> String {
        BoxFace::ALL.map(BoxFace::name).join(", ")
    }
}

impl fmt::Display for BoxFace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_axes_and_normals() {
        for (i, face) in BoxFace::ALL.into_iter().enumerate() {
            assert_eq!(face.index(), i);
            assert_eq!(BoxFace::from_index(i), Some(face));
            assert_eq!(BoxFace::from_name(face.name()), Some(face));
            assert_eq!(BoxFace::of_axis(face.axis(), face.is_high()), face);
            assert_eq!(face.opposite().opposite(), face);
            assert_eq!(face.opposite().axis(), face.axis());
            assert_eq!(face.outward_normal()[face.axis()], face.sign());
            // The name is the axis letter and min/max.
            let letter = ["x", "y", "z"][face.axis()];
            let end = if face.is_high() { "max" } else { "min" };
            assert_eq!(face.name(), format!("{letter}{end}"));
            let toml_name: BoxFace =
                serde::Deserialize::deserialize(toml::Value::String(face.name().into())).unwrap();
            assert_eq!(toml_name, face);
        }
        assert_eq!(BoxFace::Zmin.sign(), -1.0);
        assert_eq!(BoxFace::from_index(6), None);
    }

    #[test]
    fn unknown_name_lists_the_faces() {
        let e = BoxFace::parse("inlet.patch", "bottom").unwrap_err();
        assert_eq!(e.key, "inlet.patch");
        assert!(
            e.message.contains("`bottom`")
                && e.message
                    .contains("allowed: xmin, xmax, ymin, ymax, zmin, zmax"),
            "{}",
            e.message
        );
    }
}
