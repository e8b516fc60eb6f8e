//! The crate's top-level modules depend on each other one way: no import cycle, and the
//! physics modules (`dem`, `cfd`, `coupling`) import only the leaf `error` module and each
//! other as declared below. The graph is read from the sources (`crate::<module>` paths
//! outside comments), so a new import that breaks the layering fails here, naming the
//! file and the line.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The top-level module a source file belongs to (`src/dem/state.rs` → `dem`).
fn top_module(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let first = rel
        .components()
        .next()?
        .as_os_str()
        .to_string_lossy()
        .into_owned();
    let name = first.strip_suffix(".rs").unwrap_or(&first).to_string();
    (name != "lib" && name != "main").then_some(name)
}

/// Code of a line without its `//` comment (string literals containing `//` are rare
/// enough here to ignore).
fn code_of(line: &str) -> &str {
    match line.find("//") {
        Some(i) => &line[..i],
        None => line,
    }
}

/// `(from, to) -> first place seen`, for every `crate::<to>` in module `from`'s code.
fn edges(src: &Path) -> (BTreeSet<String>, BTreeMap<(String, String), String>) {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let modules: BTreeSet<String> = files.iter().filter_map(|f| top_module(src, f)).collect();
    let mut out = BTreeMap::new();
    for f in &files {
        let Some(from) = top_module(src, f) else {
            continue;
        };
        let text = std::fs::read_to_string(f).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = code_of(line);
            let mut rest = code;
            while let Some(i) = rest.find("crate::") {
                rest = &rest[i + "crate::".len()..];
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if name != from && modules.contains(&name) {
                    out.entry((from.clone(), name))
                        .or_insert_with(|| format!("{}:{}", f.display(), n + 1));
                }
            }
        }
    }
    (modules, out)
}

#[test]
fn top_level_modules_have_no_import_cycle() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let (modules, edges) = edges(&src);
    let mut adj: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (a, b) in edges.keys() {
        adj.entry(a.as_str()).or_default().push(b.as_str());
    }
    // Depth-first search for a back edge; report the cycle with a witness per edge.
    fn visit<'a>(
        m: &'a str,
        adj: &BTreeMap<&'a str, Vec<&'a str>>,
        state: &mut BTreeMap<&'a str, u8>,
        stack: &mut Vec<&'a str>,
    ) -> Option<Vec<&'a str>> {
        state.insert(m, 1);
        stack.push(m);
        for &n in adj.get(m).map(Vec::as_slice).unwrap_or(&[]) {
            match state.get(n).copied().unwrap_or(0) {
                1 => {
                    let i = stack.iter().position(|x| *x == n).unwrap();
                    let mut c = stack[i..].to_vec();
                    c.push(n);
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(n, adj, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(m, 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in &modules {
        if state.get(m.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(cycle) = visit(m, &adj, &mut state, &mut Vec::new()) {
                let witness: Vec<String> = cycle
                    .windows(2)
                    .map(|w| {
                        format!(
                            "  {} -> {} at {}",
                            w[0],
                            w[1],
                            edges[&(w[0].to_string(), w[1].to_string())]
                        )
                    })
                    .collect();
                panic!(
                    "import cycle between top-level modules: {}\n{}",
                    cycle.join(" -> "),
                    witness.join("\n")
                );
            }
        }
    }
}

#[test]
fn physics_modules_import_only_what_they_are_allowed_to() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let (_, edges) = edges(&src);
    // module -> the top-level modules it may import.
    let allowed: &[(&str, &[&str])] = &[
        ("error", &[]),
        ("signals", &[]),
        ("box_face", &["error"]),
        ("dem", &["error", "box_face"]),
        ("cfd", &["error", "box_face"]),
        ("coupling", &["error"]),
        ("output", &["error"]),
        ("case", &["error", "box_face", "dem", "cfd", "coupling"]),
    ];
    let mut bad = Vec::new();
    for ((from, to), at) in &edges {
        if let Some((_, ok)) = allowed.iter().find(|(m, _)| m == from) {
            if !ok.contains(&to.as_str()) {
                bad.push(format!("{from} imports {to} at {at} (allowed: {ok:?})"));
            }
        }
        if from == "orchestrator" && to == "verify" {
            bad.push(format!("orchestrator imports verify at {at}"));
        }
    }
    assert!(bad.is_empty(), "layering broken:\n{}", bad.join("\n"));
}
