//! `run.lock_step` decides how the orchestrator and its external engines wait for one
//! another and where they run (`yadefoam::backends::placement`); it must never change a
//! result. A short YADE/OpenFOAM upward-seepage run (settling to R < 1e-2 with the fluid
//! force below half the buoyant weight, ~2,100 steps, then 5 ms of inflow) under each policy writes byte-identical CSV files, and `summary.json` records the
//! policy and the CPUs used.

mod common;

use std::fs;
use std::path::Path;

use serde_json::Value;
use yadefoam::backends::placement::allowed_cpus;

const SHORT: [&str; 3] = [
    "settle.tolerance=1e-2",
    "settle.fluid_force_tolerance=0.5",
    "run.duration=0.005",
];
const OUTPUTS: [&str; 5] = [
    "series.csv",
    "settling.csv",
    "pressure_profiles.csv",
    "porosity_profile.csv",
    "top_particle.csv",
];

fn run(policy: &str, dem: &str, cfd: &str, out: &Path) -> Value {
    let lock = format!("run.lock_step={policy}");
    let sets = [SHORT[0], SHORT[1], SHORT[2], lock.as_str()];
    let dir = common::run("upward_seepage", dem, cfd, &sets, out);
    let summary: Value =
        serde_json::from_slice(&fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed");
    summary["results"]["lock_step"].clone()
}

#[test]
fn every_policy_gives_the_same_results_and_is_recorded() {
    if !common::yade_and_openfoam() {
        return; // reported loudly by common (and a failure when CI=true)
    }
    let tmp = tempfile::tempdir().unwrap();
    let two_cpus = allowed_cpus().len() >= 2;
    let mut reference: Option<Vec<Vec<u8>>> = None;
    for policy in ["spin", "one_core", "free"] {
        let out = tmp.path().join(policy);
        let rec = run(policy, "yade", "openfoam", &out);
        let cpus = &rec["cpus"];
        match policy {
            "spin" if two_cpus => {
                assert_eq!(rec["policy"], "spin", "{rec}");
                assert!(rec["spin_wait_s"].as_f64().unwrap() > 0.0, "{rec}");
                assert_ne!(
                    cpus["dem"], cpus["cfd"],
                    "engines on cores of their own: {rec}"
                );
            }
            "spin" | "one_core" => {
                // Without two usable CPUs "spin" runs as "one_core".
                assert_eq!(rec["policy"], "one_core", "{rec}");
                assert_eq!(rec["spin_wait_s"], 0.0, "{rec}");
                assert_eq!(cpus["dem"], cpus["cfd"], "{rec}");
                assert_eq!(cpus["dem"], cpus["orchestrator"], "{rec}");
            }
            _ => {
                assert_eq!(rec["policy"], "free", "{rec}");
                assert!(cpus.is_null(), "free places nothing: {rec}");
            }
        }
        let files: Vec<Vec<u8>> = OUTPUTS
            .iter()
            .map(|f| fs::read(out.join(f)).unwrap_or_else(|e| panic!("{policy}: {f}: {e}")))
            .collect();
        assert!(
            files[0].iter().filter(|&&c| c == b'\n').count() > 10,
            "{policy}: series.csv has rows"
        );
        match &reference {
            None => reference = Some(files),
            Some(r) => {
                for (k, f) in OUTPUTS.iter().enumerate() {
                    assert!(r[k] == files[k], "{f} differs between spin and {policy}");
                }
            }
        }
    }
}

#[test]
fn in_process_engines_are_not_placed() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = run("spin", "native", "native", &tmp.path().join("native"));
    assert!(rec["cpus"].is_null(), "{rec}");
}
