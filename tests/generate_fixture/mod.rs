//! Case files of the generator tests: a DEM-only scene whose `[dem.particles]` part the
//! test writes, loaded in-process.
#![allow(dead_code)]

use std::path::Path;

use yadefoam::case::{Case, CaseError, LoadedCase};
use yadefoam::dem::setup::ParticleInit;

/// A DEM-only case: sand (2650 kg/m³), direct stiffness `kn`, local damping 0.3,
/// friction 0.5 (26.6°), `dt`, gravity −z, the given walls and particles sections.
pub fn case_text(dt: f64, kn: f64, walls: &str, particles: &str) -> String {
    format!(
        r#"
[run]
duration = 1e-3
[dem]
dt = {dt}
[dem.contact]
stiffness = "direct"
kn = {kn}
friction_pp_deg = 26.565
friction_pw_deg = 26.565
[dem.damping]
kind = "local"
ratio = 0.3
[[dem.materials]]
name = "sand"
density = 2650.0
{walls}
{particles}
"#
    )
}

/// Six planes closing the box [lo, hi].
pub fn box_planes(lo: [f64; 3], hi: [f64; 3]) -> String {
    let mut s = String::new();
    for a in 0..3 {
        for (p, sign) in [(lo, 1.0), (hi, -1.0)] {
            let mut n = [0.0; 3];
            n[a] = sign;
            s += &format!(
                "[[dem.walls]]\nkind = \"plane\"\npoint = [{}, {}, {}]\nnormal = [{}, {}, {}]\n",
                p[0], p[1], p[2], n[0], n[1], n[2]
            );
        }
    }
    s
}

pub fn load(text: &str, sets: &[&str]) -> Result<LoadedCase, CaseError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Case::from_str(text, Path::new("generated/case.toml"), &sets)
}

/// Every pair overlapping by more than `slack` [m], by brute force.
pub fn brute_force_overlaps(ps: &[ParticleInit], slack: f64) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    for i in 0..ps.len() {
        for j in i + 1..ps.len() {
            let d = (ps[i].position - ps[j].position).norm();
            let overlap = ps[i].radius + ps[j].radius - d;
            if overlap > slack {
                out.push((i, j, overlap));
            }
        }
    }
    out
}

/// Mean and sample standard deviation.
pub fn moments(x: impl Iterator<Item = f64> + Clone) -> (f64, f64, usize) {
    let n = x.clone().count();
    let m = x.clone().sum::<f64>() / n as f64;
    let v = x.map(|a| (a - m).powi(2)).sum::<f64>() / (n as f64 - 1.0);
    (m, v.sqrt(), n)
}
