//! The case-file reference of README.md against the schema, both ways, so neither can
//! drift from the other:
//!
//! * every key of the README's key tables (first column, e.g. `dem.contact.stiffness`) is
//!   a key of the case schema: an override `--set <key>=…` on the coupled reference case
//!   is never refused as an unknown field (it may be refused for its value);
//! * every key used by a reference case file is documented: it is in a key column, or
//!   its name appears in the row of a key it lies under (`dem.contact.kn` in the row of
//!   `dem.contact.stiffness`). Below an array of tables (`[[dem.walls]]`,
//!   `[[dem.particles.random]]`) only the array is looked up, and the observers have a
//!   table of their own.

use std::collections::BTreeSet;
use std::path::Path;

use yadefoam::case::Case;

/// Rows of the README's key tables: (keys of the first column, the whole row).
fn rows() -> Vec<(Vec<String>, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("README.md")).unwrap();
    let sections = [
        "dem.",
        "output.",
        "run.",
        "fluid.",
        "mesh.",
        "cfd.",
        "coupling.",
        "settle.",
        "inlet.",
        "surcharge.",
        "head.",
    ];
    let mut out = Vec::new();
    for line in text.lines() {
        let Some(rest) = line.strip_prefix("| `") else {
            continue;
        };
        let first = rest.split(" |").next().unwrap_or("");
        let first = format!("`{first}");
        let mut keys = Vec::new();
        let mut parent = String::new();
        // The backticked names of the cell: the odd pieces between backticks.
        for tok in first.split('`').skip(1).step_by(2) {
            let k = tok.trim().to_string();
            if k.is_empty() {
                continue;
            }
            let full = if sections.iter().any(|s| k.starts_with(s)) {
                parent = k
                    .rsplit_once('.')
                    .map(|p| p.0.to_string())
                    .unwrap_or_default();
                k
            } else if !parent.is_empty() {
                format!("{parent}.{k}")
            } else {
                continue;
            };
            keys.extend(expand(&full));
        }
        if !keys.is_empty() {
            out.push((keys, line.to_string()));
        }
    }
    out
}

/// `a.{u,p}` → `a.u`, `a.p`; `<xmin…zmax>` → `xmin`; a `*` ends the key.
fn expand(key: &str) -> Vec<String> {
    let key = match (key.find('<'), key.find('>')) {
        (Some(a), Some(b)) if b > a => {
            let inner = &key[a + 1..b];
            let first = inner.split(['…', ',', '|']).next().unwrap_or(inner);
            format!("{}{}{}", &key[..a], first, &key[b + 1..])
        }
        _ => key.to_string(),
    };
    let key = key.split(".*").next().unwrap().to_string();
    if let (Some(a), Some(b)) = (key.find('{'), key.find('}')) {
        return key[a + 1..b]
            .split(',')
            .flat_map(|alt| expand(&format!("{}{}{}", &key[..a], alt.trim(), &key[b + 1..])))
            .collect();
    }
    vec![key]
}

fn probe_case() -> (String, std::path::PathBuf) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/consolidation/case.toml");
    (std::fs::read_to_string(&path).unwrap(), path)
}

#[test]
fn every_key_of_the_readme_tables_is_in_the_schema() {
    let rows = rows();
    let keys: BTreeSet<String> = rows.iter().flat_map(|(k, _)| k.clone()).collect();
    assert!(keys.len() > 30, "README key tables not found: {keys:?}");
    let (text, path) = probe_case();
    let mut unknown = Vec::new();
    for key in &keys {
        // A value no key accepts as is: a table with a key no section has.
        let set = format!("{key}={{ __probe__ = 1 }}");
        if let Err(e) = Case::from_str(&text, &path, &[set]) {
            let msg = e.to_string();
            // The probe's own field is unknown inside an existing table; an unknown README
            // key is refused at its own name.
            let last = key.rsplit('.').next().unwrap();
            if msg.contains(&format!("unknown field `{last}`")) {
                unknown.push(format!("{key}: {msg}"));
            }
        }
    }
    assert!(
        unknown.is_empty(),
        "README keys the schema does not know:\n{}",
        unknown.join("\n")
    );
}

/// Keys of a TOML table, dotted; below an array of tables only the array itself.
fn leaf_keys(prefix: &str, v: &toml::Value, out: &mut BTreeSet<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                if key == "observe" || key == "description" {
                    continue;
                }
                let array_of_tables =
                    matches!(v, toml::Value::Array(a) if a.iter().any(|x| x.is_table()));
                if array_of_tables || !v.is_table() {
                    out.insert(key);
                } else {
                    leaf_keys(&key, v, out);
                }
            }
        }
        _ => {
            out.insert(prefix.to_string());
        }
    }
}

/// `cfd.patches.zmax.p` → `cfd.patches.xmin.p`: the README names the six faces in one row.
fn faces_as_xmin(key: &str) -> String {
    key.split('.')
        .map(|s| match s {
            "xmax" | "ymin" | "ymax" | "zmin" | "zmax" => "xmin",
            s => s,
        })
        .collect::<Vec<_>>()
        .join(".")
}

/// `word` in `text`, not as part of a longer name (letters, digits, `_`).
fn contains_word(text: &str, word: &str) -> bool {
    let is_name = |c: char| c.is_alphanumeric() || c == '_';
    text.match_indices(word).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let after = text[i + word.len()..].chars().next();
        !before.is_some_and(is_name) && !after.is_some_and(is_name)
    })
}

#[test]
fn every_key_of_the_reference_cases_is_documented() {
    let rows = rows();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference");
    let mut undocumented = Vec::new();
    for entry in std::fs::read_dir(&root).unwrap() {
        let case = entry.unwrap().path().join("case.toml");
        let Ok(text) = std::fs::read_to_string(&case) else {
            continue;
        };
        let v: toml::Value = toml::from_str(&text).unwrap();
        let mut keys = BTreeSet::new();
        leaf_keys("", &v, &mut keys);
        for key in keys {
            let key = faces_as_xmin(&key);
            let direct = rows.iter().any(|(k, _)| k.contains(&key));
            let name = key.rsplit('.').next().unwrap();
            let under = rows.iter().any(|(ks, row)| {
                ks.iter().any(|k| {
                    let parent = k.rsplit_once('.').map_or("", |p| p.0);
                    (key.starts_with(&format!("{k}.")) || key.starts_with(&format!("{parent}.")))
                        && contains_word(row, name)
                })
            });
            if !direct && !under {
                undocumented.push(format!("{}: {key}", case.display()));
            }
        }
    }
    assert!(
        undocumented.is_empty(),
        "keys of reference cases missing from README.md's tables:\n{}",
        undocumented.join("\n")
    );
}

#[test]
fn the_readme_check_can_fail() {
    // A key the schema lacks is caught by the probe of the first test.
    let (text, path) = probe_case();
    let e = Case::from_str(&text, &path, &["dem.no_such_key={ __probe__ = 1 }".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `no_such_key`"), "{e}");
    assert_eq!(
        expand("cfd.patches.<xmin…zmax>.{u,p}"),
        ["cfd.patches.xmin.u", "cfd.patches.xmin.p"]
    );
    assert_eq!(
        expand("cfd.solvers.{p,u}.*"),
        ["cfd.solvers.p", "cfd.solvers.u"]
    );
    assert!(contains_word("`lattice = {counts, radius}`", "counts"));
    assert!(!contains_word("`kn_wall`", "kn"));
}
