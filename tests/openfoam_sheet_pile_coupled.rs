//! The coupled sheet-pile case (`reference/sheet_pile/case.toml`, SPEC §4.4) on
//! native/OpenFOAM against native/native, at the first two head levels (200 and 300 Pa):
//! the box-side parts kb/hl, the pile's baffle, the DEM facet and the head schedule (a
//! fresh OpenFOAM case per level, `openfoam-load-<k>`) through the external solver.
//!
//! Needs porousIcoFoam (scripts/install-externals.sh): without it the test fails when
//! CI=true and otherwise prints SKIPPED.

use std::path::Path;

mod common;

fn levels(dir: &Path) -> Vec<(f64, f64, f64, f64)> {
    let text = std::fs::read_to_string(dir.join("flow_vs_exit_gradient.csv")).unwrap();
    let mut lines = text.lines();
    let h: Vec<&str> = lines.next().unwrap().split(',').collect();
    let c = |n: &str| h.iter().position(|x| *x == n).unwrap();
    let (p, ie, q, st) = (
        c("p_upstream"),
        c("exit_gradient"),
        c("flow_rate"),
        c("steady"),
    );
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[p], v[ie], v[q], v[st])
        })
        .collect()
}

#[test]
fn native_openfoam_matches_native_native_at_200_and_300_pa() {
    if !common::openfoam() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let sets = [
        "head.pressures=[200.0, 300.0]",
        "observe.vtk.interval=100000",
    ];
    let native = common::run(
        "reference/sheet_pile/case.toml",
        "native",
        "native",
        &sets,
        &tmp.path().join("native"),
    );
    let foam = common::run(
        "reference/sheet_pile/case.toml",
        "native",
        "openfoam",
        &sets,
        &tmp.path().join("openfoam"),
    );
    assert!(
        foam.join("openfoam-load-1").is_dir(),
        "a fresh OpenFOAM case for the second level"
    );
    let (a, b) = (levels(&native), levels(&foam));
    assert_eq!(a.len(), 2);
    assert_eq!(b.len(), 2);
    for ((pa, ia, qa, sa), (pb, ib, qb, sb)) in a.iter().zip(&b) {
        assert_eq!(pa, pb);
        assert_eq!((*sa, *sb), (1.0, 1.0), "both levels steady at {pa} Pa");
        // Both fluid engines solve the same discrete equations (face-flux coupling; the
        // fluid-only comparison of tests/openfoam_sheet_pile.rs agrees to 2e-15 of p_kb);
        // here the grains respond to each engine's field over 10^4 coupled steps, and the
        // levels end at the step the steady criterion is met. Measured: q within 1.9e-7 and
        // 1.6e-4, i_e within 1.1e-4 and 2.3e-5 relative at 200 and 300 Pa; 1e-3 leaves a
        // margin of 6 and still fails
        // a lost baffle or part (tens of per cent) or a level started with the wrong head.
        let dq = (qa - qb).abs() / qa.abs();
        let di = (ia - ib).abs() / ia.abs();
        eprintln!("p_kb = {pa} Pa: q {qa:e} / {qb:e} ({dq:.1e}), i_e {ia} / {ib} ({di:.1e})");
        assert!(
            dq < 1e-3,
            "discharge at {pa} Pa: native {qa}, OpenFOAM {qb}"
        );
        assert!(
            di < 1e-3,
            "exit gradient at {pa} Pa: native {ia}, OpenFOAM {ib}"
        );
    }
}
