//! The `box` template family (`openfoam_case_templates/box`, embedded at compile time) and
//! its rendering: every `@@NAME@@` placeholder replaced from the values of [`box_values`].

use std::collections::BTreeMap;
use std::path::Path;

use super::values::box_values;
use super::{FoamCase, RenderError};

/// The `box` template: (path inside the case, text).
pub const BOX_TEMPLATE: &[(&str, &str)] = &[
    (
        "0/U",
        include_str!("../../../../openfoam_case_templates/box/0/U"),
    ),
    (
        "0/p",
        include_str!("../../../../openfoam_case_templates/box/0/p"),
    ),
    (
        "0/n",
        include_str!("../../../../openfoam_case_templates/box/0/n"),
    ),
    (
        "0/nOld",
        include_str!("../../../../openfoam_case_templates/box/0/nOld"),
    ),
    (
        "0/Ksl",
        include_str!("../../../../openfoam_case_templates/box/0/Ksl"),
    ),
    (
        "0/Up",
        include_str!("../../../../openfoam_case_templates/box/0/Up"),
    ),
    (
        "constant/transportProperties",
        include_str!("../../../../openfoam_case_templates/box/constant/transportProperties"),
    ),
    (
        "system/blockMeshDict",
        include_str!("../../../../openfoam_case_templates/box/system/blockMeshDict"),
    ),
    (
        "system/controlDict",
        include_str!("../../../../openfoam_case_templates/box/system/controlDict"),
    ),
    (
        "system/fvSchemes",
        include_str!("../../../../openfoam_case_templates/box/system/fvSchemes"),
    ),
    (
        "system/fvSolution",
        include_str!("../../../../openfoam_case_templates/box/system/fvSolution"),
    ),
    (
        "system/decomposeParDict",
        include_str!("../../../../openfoam_case_templates/box/system/decomposeParDict"),
    ),
];

/// A placeholder without a value is an error (nothing is half-rendered silently).
pub fn render_template(
    files: &[(&str, &str)],
    values: &BTreeMap<String, String>,
    dest: &Path,
) -> Result<(), RenderError> {
    for (rel, text) in files {
        let mut out = String::with_capacity(text.len());
        let mut rest = *text;
        while let Some(start) = rest.find("@@") {
            out.push_str(&rest[..start]);
            let after = &rest[start + 2..];
            let end = after.find("@@").ok_or_else(|| RenderError::Unreplaced {
                file: rel.to_string(),
                name: after.chars().take(20).collect(),
            })?;
            let name = &after[..end];
            let value = values.get(name).ok_or_else(|| RenderError::Unreplaced {
                file: rel.to_string(),
                name: name.to_string(),
            })?;
            out.push_str(value);
            rest = &after[end + 2..];
        }
        out.push_str(rest);
        let path = dest.join(rel);
        let io = |source| RenderError::Io {
            path: path.clone(),
            source,
        };
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(io)?;
        }
        std::fs::write(&path, out).map_err(io)?;
    }
    Ok(())
}

/// Renders `case` from the `box` template into `dest` (created if needed).
pub fn render_box_case(case: &FoamCase, dest: &Path) -> Result<(), RenderError> {
    let values = box_values(case)?;
    render_template(BOX_TEMPLATE, &values, dest)
}

/// Renders only the `0/` files of `case` into `dest` (after a mesh edit, which rewrites
/// them with default conditions on the patches it adds).
pub fn render_box_fields(case: &FoamCase, dest: &Path) -> Result<(), RenderError> {
    let values = box_values(case)?;
    let fields: Vec<(&str, &str)> = BOX_TEMPLATE
        .iter()
        .copied()
        .filter(|(path, _)| path.starts_with("0/"))
        .collect();
    render_template(&fields, &values, dest)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backends::openfoam::render::fixtures::column;
    use crate::backends::openfoam::render::CellValues;

    #[test]
    fn every_template_placeholder_gets_a_value() {
        let values = box_values(&column()).unwrap();
        for (file, text) in BOX_TEMPLATE {
            let mut rest = *text;
            while let Some(s) = rest.find("@@") {
                let after = &rest[s + 2..];
                let e = after.find("@@").unwrap();
                assert!(values.contains_key(&after[..e]), "{file}: {}", &after[..e]);
                rest = &after[e + 2..];
            }
        }
    }

    #[test]
    fn renders_column_conditions() {
        let dir = tempfile::tempdir().unwrap();
        let mut case = column();
        case.initial.pressure = CellValues::PerCell((0..52).map(|k| 10.0 * k as f64).collect());
        render_box_case(&case, dir.path()).unwrap();
        let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();
        let bm = read("system/blockMeshDict");
        assert!(bm.contains("(1 1 52)"), "{bm}");
        assert!(bm.contains("(0e0 0e0 -2e-3)"), "{bm}");
        // Upper corner origin + dims·spacing (−0.002 + 52·0.002 up to round-off).
        let z1: f64 = bm
            .split("(1e-3 1e-3 ")
            .nth(2)
            .and_then(|r| r.split(')').next())
            .and_then(|t| t.parse().ok())
            .expect("upper corner vertex");
        assert!((z1 - 0.102).abs() < 1e-15, "{z1}");
        assert!(!bm.contains("@@"));
        let n = read("0/n");
        // Superficial inlet: n zero gradient on zmin and u* listed for the solver, which sets
        // U_b = u*/n_b (flux u*·S).
        let zmin = &n[n.find("zmin").unwrap()..];
        assert!(zmin.starts_with("zmin\n    {\n        type zeroGradient;"));
        let tp = read("constant/transportProperties");
        assert!(tp.contains("zmin (0e0 0e0 5e-3);"), "{tp}");
        assert!(tp.contains("pressureVelocityCoupling faceFlux;"), "{tp}");
        let p = read("0/p");
        // Pressure is rendered kinematic: 10 Pa / 1000 kg/m³.
        assert!(
            p.contains("nonuniform List<scalar> 52\n(\n0e0\n1e-2\n"),
            "{p}"
        );
        assert!(tp.contains("nu              9.84e-7;"), "{tp}");
        assert!(read("system/fvSchemes").contains("Gauss upwind"));
    }

    #[test]
    fn missing_placeholder_value_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let e = render_template(&[("a", "x @@NOPE@@ y")], &BTreeMap::new(), dir.path());
        assert!(matches!(e, Err(RenderError::Unreplaced { name, .. }) if name == "NOPE"));
    }
}
