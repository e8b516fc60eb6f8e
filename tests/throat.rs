//! The `throat` observer on the hopper of `reference/hopper` (a 12-facet funnel, outlet
//! circumradius 4 mm): 1 mm spheres flow through the 8 mm opening (`stable = false`, every
//! particle above it passed), 5 mm spheres (d/opening ≈ 0.6, SPEC §4.6: "≥ 0.6 always
//! stable") arch over it (`stable = true`); the rule is recorded and the stage stops at
//! the decision. A gate over the outlet holds the small grains while they settle, and
//! `run.remove_walls` opens it when the run stage starts.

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

#[test]
fn a_gate_holds_the_grains_while_they_settle_and_opens_at_the_run_stage() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(case(dir.path())).unwrap();
    let path = dir.path().join("gated.toml");
    // Two triangles over the hexagonal outlet (circumradius 4 mm at z = 20 mm).
    std::fs::write(
        &path,
        base.replace(
            "[run]\n",
            "[run]\nremove_walls = [\"gate_a\", \"gate_b\"]\n",
        ) + r#"
[settle]
tolerance = 0.05
min_time = 0.05
max_time = 1.0

[[dem.walls]]
kind = "facet"
name = "gate_a"
vertices = [[0.014, 0.014, 0.0199], [0.026, 0.014, 0.0199], [0.026, 0.026, 0.0199]]

[[dem.walls]]
kind = "facet"
name = "gate_b"
vertices = [[0.014, 0.014, 0.0199], [0.026, 0.026, 0.0199], [0.014, 0.026, 0.0199]]
"#,
    )
    .unwrap();
    let out = dir.path().join("run");
    let r = results(&path, &out, 600, "[0.8e-3, 1.2e-3]");
    assert_eq!(r["stable"], false, "{r}");
    assert_eq!(r["decided_by"], "all passed", "{r}");
    // While settling, the gate held them: the grains above the outlet settled, then passed.
    assert!(r["settling"]["time_s"].as_f64().unwrap() >= 0.05, "{r}");
    assert!(r["particles_passed"].as_u64().unwrap() > 100, "{r}");
    // A name that is no wall is refused before the run.
    let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .arg("run")
        .arg(&path)
        .args(["--set", "run.remove_walls=[\"nope\"]", "--out"])
        .arg(dir.path().join("never"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("run.remove_walls[0]") && e.contains("gate_a"),
        "{e}"
    );
}
