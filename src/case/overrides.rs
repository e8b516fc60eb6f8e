//! `--set key.path=value` overrides, applied to the parsed TOML tree before it is typed,
//! so an override is checked exactly like the file (unknown key, wrong type, range).
//!
//! The value is read as a TOML value (`1e-4`, `true`, `[0, 0, 1]`, `"text"`); anything
//! that is not valid TOML is taken as a string (`--set dem.damping.kind=viscous`).
//! Path segments that are numbers index arrays (`dem.particles.list.0.radius`).

use crate::error::CaseError;

/// Apply one `key.path=value` override to `root`.
pub fn apply(root: &mut toml::Value, spec: &str) -> Result<(), CaseError> {
    let Some((key, raw)) = spec.split_once('=') else {
        return Err(CaseError::invalid(
            spec,
            "an override must look like --set key.path=value (e.g. --set dem.dt=1e-4)",
        ));
    };
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|s| s.is_empty()) {
        return Err(CaseError::invalid(spec, "empty key segment in --set"));
    }
    let raw = raw.trim();
    let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(raw.into())),
        Err(_) => toml::Value::String(raw.into()),
    };
    let segments: Vec<&str> = key.split('.').collect();
    let mut node = root;
    for (depth, seg) in segments.iter().enumerate() {
        let last = depth + 1 == segments.len();
        let here = segments[..=depth].join(".");
        node = match node {
            toml::Value::Table(t) => {
                if last {
                    t.insert((*seg).to_string(), value);
                    return Ok(());
                }
                t.entry((*seg).to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(a) => {
                let idx: usize = seg.parse().map_err(|_| {
                    CaseError::invalid(
                        &here,
                        format!("`{seg}` indexes an array: use a number 0..{}", a.len()),
                    )
                })?;
                let len = a.len();
                let slot = a.get_mut(idx).ok_or_else(|| {
                    CaseError::invalid(&here, format!("index {idx} is out of range 0..{len}"))
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => {
                return Err(CaseError::invalid(
                    &here,
                    format!(
                        "`{}` is a plain value, it has no key `{seg}`",
                        segments[..depth].join(".")
                    ),
                ))
            }
        };
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_values_arrays_and_strings() {
        let mut v: toml::Value =
            toml::from_str("[dem]\ndt = 1e-3\n[[dem.list]]\nr = 1.0\n").unwrap();
        apply(&mut v, "dem.dt=1e-4").unwrap();
        apply(&mut v, "dem.kind=viscous").unwrap();
        apply(&mut v, "dem.list.0.r=2.5").unwrap();
        assert_eq!(v["dem"]["dt"].as_float(), Some(1e-4));
        assert_eq!(v["dem"]["kind"].as_str(), Some("viscous"));
        assert_eq!(v["dem"]["list"][0]["r"].as_float(), Some(2.5));
        assert!(apply(&mut v, "dem.list.3.r=1").is_err());
        assert!(apply(&mut v, "nonsense").is_err());
    }
}
