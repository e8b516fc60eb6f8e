//! Acceptance of the contact-mechanics cases (SPEC §4.1–§4.2): the native DEM against the
//! analytical / RK45 references for the three damping kinds, at dt = 1e-3 and 1e-4 s.
//! The tolerances and their reasons are in `reference/<case>/reference.toml`: max error over
//! the first bounce (two particles: first 0.5 s) as a fraction of the radius at dt = 1e-4 s,
//! the error ratio between dt = 1e-3 and 1e-4 s, the bounce time at dt = 1e-3 s.

use yadefoam::verify::cases::{run_case, Ctx};

fn check(name: &str) {
    let dir = tempfile::tempdir().unwrap();
    let ctx = Ctx {
        out: dir.path().to_path_buf(),
        full: false,
        sets: vec![],
    };
    let reports = run_case(name, &ctx).unwrap();
    assert!(!reports.is_empty());
    for r in reports {
        println!("{r}");
        assert!(r.checks.len() >= 6, "{}: too few checks", r.title);
        assert!(r.all_passed(), "{} failed:\n{r}", r.title);
    }
    let png = dir.path().join(format!("{name}.png"));
    let len = std::fs::metadata(&png).map(|m| m.len()).unwrap_or(0);
    assert!(
        len > 10_000,
        "{} missing or trivial ({len} bytes)",
        png.display()
    );
}

#[test]
fn free_fall_matches_the_analytical_bounce() {
    check("free_fall");
}

#[test]
fn two_particle_matches_the_rk45_reference() {
    check("two_particle");
}
