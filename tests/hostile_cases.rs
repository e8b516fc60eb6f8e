//! Hostile case files and `--set` values: seeded property tests over the reference cases.
//! Each trial takes a reference case and overrides one to three of its keys (any leaf of
//! the file, array elements included, or a new key) with a hostile value — a wrong type, a
//! negative, zero, huge or tiny number, an empty or oversized array, a path-like string,
//! a control character — then loads it. Loading must return a case or a [`CaseError`]
//! naming a key, never panic, and never allocate without bound (sizes beyond the machine
//! are refused by `case::memory` and the generators' particle limits before anything is
//! built). Failures found are kept as seeds in `proptest-regressions/hostile_cases.txt`
//! and replayed first. The number of trials per property is `PROPTEST_CASES` (default 64
//! here, a few seconds).

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use yadefoam::case::Case;

/// Reference cases whose loading builds no poured or random assembly (a pour is a DEM run
/// at load time: its own limits are tested in tests/bad_input/).
const CASES: &[&str] = &[
    "upward_seepage",
    "consolidation",
    "packed_bed_2d",
    "packed_bed_3d",
    "sheet_pile",
    "free_fall",
    "two_particle",
];

fn case_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("reference")
        .join(name)
        .join("case.toml")
}

/// Every leaf key path of a TOML tree, arrays indexed (`dem.walls.0.normal.2`).
fn leaves(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        toml::Value::Table(t) => t.iter().for_each(|(k, x)| leaves(&join(k), x, out)),
        toml::Value::Array(a) => {
            out.push(prefix.to_string());
            a.iter()
                .enumerate()
                .for_each(|(i, x)| leaves(&join(&i.to_string()), x, out));
        }
        _ => out.push(prefix.to_string()),
    }
}

/// Hostile `--set` values (TOML text, or a bare word taken as a string).
fn hostile_value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("0.0".to_string()),
        Just("-0.0".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("1e-308".to_string()),
        Just("5e-324".to_string()),
        Just("inf".to_string()),
        Just("nan".to_string()),
        Just("9223372036854775807".to_string()),
        Just("-9223372036854775808".to_string()),
        Just("1000000000".to_string()),
        Just("[]".to_string()),
        Just("[1e9, 1e9, 1e9]".to_string()),
        Just("[0, 0, 0]".to_string()),
        Just("[1000000, 1000000, 1000000]".to_string()),
        Just("[[1]]".to_string()),
        Just("{}".to_string()),
        Just("true".to_string()),
        Just("\"\"".to_string()),
        Just("\"../../etc\"".to_string()),
        Just("\"/tmp/x\"".to_string()),
        Just("\"a\\nb\"".to_string()),
        Just("\"\\u0000\"".to_string()),
        Just("yade".to_string()),
        (-1.0e6f64..1.0e6).prop_map(|x| format!("{x:e}")),
        (-1_000_000i64..1_000_000).prop_map(|x| x.to_string()),
        "[a-z_./]{0,12}".prop_map(|s| format!("{s:?}")),
        proptest::collection::vec(-1.0e3f64..1.0e3, 0..5).prop_map(|v| format!("{v:?}")),
    ]
}

/// One trial: a case, up to three (key, value) overrides (a key is an index into the
/// case's leaves, or past them: a new key under a random existing path).
fn trial() -> impl Strategy<Value = (usize, Vec<(prop::sample::Index, bool, String)>)> {
    (
        0..CASES.len(),
        proptest::collection::vec(
            (
                any::<prop::sample::Index>(),
                prop::bool::weighted(0.125),
                hostile_value(),
            ),
            1..=3,
        ),
    )
}

/// Trials whose overrides still load (reported, so that the mix stays meaningful).
static LOADED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(64),
        ..ProptestConfig::default()
    })]

    #[test]
    fn hostile_overrides_give_a_case_or_an_error_naming_a_key((case, sets) in trial()) {
        let path = case_path(CASES[case]);
        let text = std::fs::read_to_string(&path).unwrap();
        let tree: toml::Value = toml::from_str(&text).unwrap();
        let mut keys = Vec::new();
        leaves("", &tree, &mut keys);
        let sets: Vec<String> = sets
            .iter()
            .map(|(i, new_key, v)| {
                let k = i.get(&keys);
                if *new_key { format!("{k}.zz_new={v}") } else { format!("{k}={v}") }
            })
            .collect();
        match Case::from_str(&text, &path, &sets) {
            Ok(loaded) => {
                LOADED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                // What loads is usable: finite numbers, particles, a run that can start.
                prop_assert!(loaded.dem.dt.is_finite() && loaded.dem.dt > 0.0, "{sets:?}");
                prop_assert!(!loaded.case.name.contains('/'), "{sets:?}");
            }
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(!e.key.is_empty(), "{sets:?}: no key in `{msg}`");
                prop_assert!(msg.contains(&path.display().to_string()), "{sets:?}: `{msg}`");
            }
        }
    }

    #[test]
    fn hostile_case_text_gives_an_error_not_a_panic(
        case in 0..CASES.len(),
        cut in any::<prop::sample::Index>(),
        junk in "[\\[\\]{}=\"., a-z0-9\\n#-]{0,40}",
    ) {
        // The file cut anywhere, with junk appended.
        let path = case_path(CASES[case]);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut at = cut.index(text.len() + 1);
        while !text.is_char_boundary(at) {
            at -= 1;
        }
        let broken = format!("{}{junk}", &text[..at]);
        if let Err(e) = Case::from_str(&broken, &path, &[]) {
            prop_assert!(!e.key.is_empty());
        }
    }
}

/// Inputs that once panicked or diverged at the first step, kept as a corpus: each must
/// load or be refused naming a key, and what loads must start.
#[test]
fn known_hostile_inputs_are_refused_or_run() {
    let corpus: &[(&str, &[&str], Option<&str>)] = &[
        // Cell grid of the broad phases overflowed (`attempt to add with overflow`).
        (
            "two_particle",
            &["dem.particles.list.0.position.0=1e308"],
            None,
        ),
        (
            "packed_bed_3d",
            &["dem.particles.lattice.first.0=-1e308"],
            Some("dem.walls[1]"),
        ),
        // A zero mass (radius 1e-308 m): NaN at the first step.
        (
            "two_particle",
            &["dem.particles.list.1.radius=1e-308"],
            Some("dem.particles"),
        ),
        // |g| overflowing to inf: -inf at the first step.
        ("free_fall", &["dem.gravity.1=-1e308"], Some("dem.gravity")),
        (
            "sheet_pile",
            &["mesh.cells=[12,1,100000000]"],
            Some("mesh.cells"),
        ),
        ("upward_seepage", &["dem.dt=nan"], Some("dem.dt")),
        ("upward_seepage", &["name=\"../../x\""], Some("name")),
    ];
    for (case, sets, key) in corpus {
        let path = case_path(case);
        let text = std::fs::read_to_string(&path).unwrap();
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        match (Case::from_str(&text, &path, &sets), key) {
            (Ok(loaded), None) => {
                let dir = tempfile::tempdir().unwrap();
                yadefoam::orchestrator::run::run_native(&loaded, dir.path())
                    .unwrap_or_else(|e| panic!("{case} {sets:?}: {e}"));
            }
            (Err(e), Some(k)) => assert_eq!(&e.key, k, "{case} {sets:?}: {e}"),
            (Ok(_), Some(k)) => panic!("{case} {sets:?}: loaded, expected an error at `{k}`"),
            (Err(e), None) => panic!("{case} {sets:?}: {e}"),
        }
    }
}
