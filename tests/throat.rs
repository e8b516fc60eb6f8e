//! The `throat` observer on the hopper of `reference/hopper` (a 12-facet funnel, outlet
//! circumradius 4 mm): 1 mm spheres flow through the 8 mm opening (`stable = false`, every
//! particle above it passed), 5 mm spheres (d/opening ≈ 0.6, SPEC §4.6: "≥ 0.6 always
//! stable") arch over it (`stable = true`); the rule is recorded and the stage stops at
//! the decision.

use std::path::Path;
use std::process::Command;

fn case(dir: &Path) -> std::path::PathBuf {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/hopper/case.toml"),
    )
    .unwrap();
    let path = dir.join("hopper_throat.toml");
    std::fs::write(
        &path,
        base + r#"
[observe.throat]
kind = "throat"
center = [0.02, 0.02, 0.02]
radius = 0.004
hold_time = 0.03
ratio_tolerance = 0.01
"#,
    )
    .unwrap();
    path
}

fn results(case: &Path, out: &Path, count: usize, d: &str) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .arg("run")
        .arg(case)
        .args(["--set", "run.duration=0.8", "--set"])
        .arg(format!("dem.particles.random.0.count={count}"))
        .arg("--set")
        .arg(format!("dem.particles.random.0.diameter.uniform={d}"))
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    s["results"].clone()
}

#[test]
fn small_grains_flow_through_and_large_ones_arch() {
    let dir = tempfile::tempdir().unwrap();
    let case = case(dir.path());
    let small = results(&case, &dir.path().join("small"), 600, "[0.8e-3, 1.2e-3]");
    assert_eq!(small["stable"], false, "{small}");
    assert_eq!(small["decided_by"], "all passed", "{small}");
    assert!(small["particles_passed"].as_u64().unwrap() > 100, "{small}");
    let t = small["decision_time_s"].as_f64().unwrap();
    assert!(t < 0.8, "decided before the time limit: {small}");
    let large = results(&case, &dir.path().join("large"), 150, "[4.0e-3, 6.0e-3]");
    assert_eq!(large["stable"], true, "{large}");
    assert_eq!(large["decided_by"], "arch", "{large}");
    assert!(large["particles_passed"].as_u64().unwrap() < 10, "{large}");
    assert!(
        large["throat_rule"].as_str().unwrap().contains("0.03 s"),
        "{large}"
    );
    // The stage stopped at the decision: the run is shorter than the limit.
    let loading = large["loading_time_s"].as_f64().unwrap();
    assert!(loading < 0.8 - 1e-9, "{large}");
}
