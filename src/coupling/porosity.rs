//! Cell porosity, cell-mean particle velocity and cell-mean diameter (SPEC §1.1, §1.4).
//!
//! Models ([`PorosityModel`], chosen by name in the case file):
//!
//! * `centre`: each sphere's whole volume goes to the cell containing its centre (the
//!   dissertation's method; SPEC §1.1 evidence from Tables 6.1 and 7.4).
//! * `divided`: each sphere's volume is split across the cells it overlaps by the exact volume
//!   of the sphere–box intersection. The volume is ∫ A(z) dz, where A is the closed-form area of
//!   a disk ∩ rectangle (inclusion–exclusion of quadrant areas). The integrand is analytic
//!   between the heights where the disk radius passes an edge or a corner of the rectangle; the
//!   integral is split there and each piece is integrated by 20-point Gauss–Legendre after the
//!   substitution z = a + (b − a)(3u² − 2u³), which turns the (z − z_b)^{3/2} behaviour at the
//!   breakpoints into an analytic integrand. Measured accuracy: relative error ≤ 1e-13 of the
//!   sphere volume (tests: cap volumes, octants, conservation over random placements). The part
//!   of a sphere outside the grid is not counted.
//!
//! Outputs per cell (SPEC §1.1): porosity n = 1 − V_s/V_cell clamped to [n_floor, 1] (n = 1 in
//! empty cells), volume-weighted mean particle velocity Ū_p = Σ V u / Σ V and volume-weighted
//! mean diameter (SPEC §1.4 [U]); zero in empty cells. Everything is written into a
//! caller-owned [`CellFields`]; nothing is allocated per call.
//!
//! To add a model: a new variant and its per-sphere volume distribution in [`PorosityModel::compute`].

use std::sync::OnceLock;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::grid::CellGrid;
use super::{check_len, CouplingError};

/// Particle data as seen by the coupling (slices of equal length; SI units).
#[derive(Debug, Clone, Copy)]
pub struct ParticleView<'a> {
    /// Centres [m].
    pub positions: &'a [Vector3<f64>],
    /// Translational velocities [m/s].
    pub velocities: &'a [Vector3<f64>],
    /// Radii [m].
    pub radii: &'a [f64],
}

impl ParticleView<'_> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Check that all slices have the same length.
    pub fn check(&self) -> Result<(), CouplingError> {
        check_len("velocities", self.velocities.len(), self.len())?;
        check_len("radii", self.radii.len(), self.len())
    }
}

/// Volume of a sphere of radius r [m³].
pub fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * r * r * r
}

/// Per-cell particle fields (one entry per cell of the grid).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellFields {
    /// Porosity n (clamped to [n_floor, 1]).
    pub porosity: Vec<f64>,
    /// Solid volume V_s in the cell [m³] (unclamped).
    pub solid_volume: Vec<f64>,
    /// Volume-weighted mean particle velocity Ū_p [m/s] (0 in empty cells).
    pub mean_velocity: Vec<Vector3<f64>>,
    /// Volume-weighted mean particle diameter [m] (0 in empty cells).
    pub mean_diameter: Vec<f64>,
}

impl CellFields {
    /// Buffers for `n_cells` cells (all empty: n = 1).
    pub fn new(n_cells: usize) -> Self {
        CellFields {
            porosity: vec![1.0; n_cells],
            solid_volume: vec![0.0; n_cells],
            mean_velocity: vec![Vector3::zeros(); n_cells],
            mean_diameter: vec![0.0; n_cells],
        }
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.porosity.len()
    }

    /// Whether cell `c` holds any particle volume.
    pub fn occupied(&self, c: usize) -> bool {
        self.solid_volume[c] > 0.0
    }
}

/// How a particle's volume is assigned to cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PorosityModel {
    /// Whole volume to the cell of the centre (SPEC §1.1; the source's model). The porosity
    /// of a cell jumps by V_p/V_cell when a centre crosses a face (`case::limits`).
    Centre,
    /// Exact split of the volume over the overlapped cells: continuous in the positions
    /// (the default).
    #[default]
    Divided,
}

impl PorosityModel {
    /// Fill `out` from the particles. `floor` is the lower porosity clamp n_floor.
    pub fn compute(
        &self,
        grid: &CellGrid,
        particles: &ParticleView,
        floor: f64,
        out: &mut CellFields,
    ) -> Result<(), CouplingError> {
        particles.check()?;
        let nc = grid.n_cells();
        check_len("porosity buffer", out.porosity.len(), nc)?;
        check_len("solid_volume buffer", out.solid_volume.len(), nc)?;
        check_len("mean_velocity buffer", out.mean_velocity.len(), nc)?;
        check_len("mean_diameter buffer", out.mean_diameter.len(), nc)?;
        out.solid_volume.fill(0.0);
        out.mean_velocity.fill(Vector3::zeros());
        out.mean_diameter.fill(0.0);
        for p in 0..particles.len() {
            let (x, u, r) = (
                particles.positions[p],
                particles.velocities[p],
                particles.radii[p],
            );
            let v = sphere_volume(r);
            match self {
                PorosityModel::Centre => {
                    if let Some(c) = grid.cell_of(&x) {
                        deposit(out, c, v, &u, 2.0 * r);
                    }
                }
                PorosityModel::Divided => {
                    let ri = grid.axis_range(0, x.x - r, x.x + r);
                    let rj = grid.axis_range(1, x.y - r, x.y + r);
                    let rk = grid.axis_range(2, x.z - r, x.z + r);
                    for k in rk {
                        for j in rj.clone() {
                            for i in ri.clone() {
                                let (lo, hi) = grid.bounds_ijk([i, j, k]);
                                let vc = sphere_box_volume(&x, r, &lo, &hi);
                                if vc > 0.0 {
                                    deposit(out, grid.index(i, j, k), vc, &u, 2.0 * r);
                                }
                            }
                        }
                    }
                }
            }
        }
        let vcell = grid.cell_volume();
        for c in 0..nc {
            let vs = out.solid_volume[c];
            if vs > 0.0 {
                out.mean_velocity[c] /= vs;
                out.mean_diameter[c] /= vs;
                out.porosity[c] = (1.0 - vs / vcell).clamp(floor, 1.0);
            } else {
                out.porosity[c] = 1.0;
            }
        }
        Ok(())
    }
}

fn deposit(out: &mut CellFields, c: usize, v: f64, u: &Vector3<f64>, d: f64) {
    out.solid_volume[c] += v;
    out.mean_velocity[c] += u * v;
    out.mean_diameter[c] += d * v;
}

/// Exact volume of the intersection of the sphere (centre, r) with the box [lo, hi] [m³]
/// (quadrature as described in the module header; relative accuracy ≈ 1e-13).
pub fn sphere_box_volume(
    centre: &Vector3<f64>,
    r: f64,
    lo: &Vector3<f64>,
    hi: &Vector3<f64>,
) -> f64 {
    if r <= 0.0 {
        return 0.0;
    }
    let a = lo - centre;
    let b = hi - centre;
    if (0..3).any(|i| b[i] <= -r || a[i] >= r || b[i] <= a[i]) {
        return 0.0;
    }
    // Axes along which the box cuts the sphere.
    let cut = |i: usize| a[i] > -r || b[i] < r;
    match (cut(0), cut(1), cut(2)) {
        (false, false, false) => return sphere_volume(r),
        // A slab of the sphere (the common case of a sphere straddling one face):
        // π [r² (z1 − z0) − (z1³ − z0³)/3], exact.
        (true, false, false) | (false, true, false) | (false, false, true) => {
            let i = (0..3).find(|&i| cut(i)).expect("one cut axis");
            let (z0, z1) = (a[i].max(-r), b[i].min(r));
            return std::f64::consts::PI * (r * r * (z1 - z0) - (z1.powi(3) - z0.powi(3)) / 3.0);
        }
        _ => {}
    }
    let (x0, x1, y0, y1) = (a.x, b.x, a.y, b.y);
    let z0 = a.z.max(-r);
    let z1 = b.z.min(r);
    // Breakpoints: heights where ρ(z) = √(r² − z²) equals an edge or corner distance.
    let mut bps = [0.0f64; 18];
    let mut nb = 0;
    let r2 = r * r;
    let mut push = |q2: f64| {
        if q2 < r2 {
            let z = (r2 - q2).sqrt();
            for zz in [z, -z] {
                if zz > z0 && zz < z1 && nb < bps.len() {
                    bps[nb] = zz;
                    nb += 1;
                }
            }
        }
    };
    for xe in [x0, x1] {
        push(xe * xe);
    }
    for ye in [y0, y1] {
        push(ye * ye);
    }
    for xe in [x0, x1] {
        for ye in [y0, y1] {
            push(xe * xe + ye * ye);
        }
    }
    let bps = &mut bps[..nb];
    bps.sort_by(f64::total_cmp);
    let (nodes, weights) = gauss_legendre_20();
    let mut total = 0.0;
    let mut za = z0;
    for zb in bps.iter().copied().chain(std::iter::once(z1)) {
        if zb > za {
            let len = zb - za;
            let mut s = 0.0;
            for (t, w) in nodes.iter().zip(weights.iter()) {
                // u ∈ [0, 1]; z = za + len (3u² − 2u³), dz = len 6u(1 − u) du.
                let u = 0.5 * (t + 1.0);
                let z = za + len * u * u * (3.0 - 2.0 * u);
                let jac = len * 6.0 * u * (1.0 - u);
                let rho2 = (r2 - z * z).max(0.0);
                s += w * jac * disk_rect_area(rho2.sqrt(), x0, x1, y0, y1);
            }
            total += 0.5 * s;
        }
        za = zb;
    }
    total
}

/// Area of the disk of radius ρ (centred at the origin) inside [x0, x1] × [y0, y1].
fn disk_rect_area(rho: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    if rho <= 0.0 {
        return 0.0;
    }
    quadrant(x0, y0, rho) - quadrant(x1, y0, rho) - quadrant(x0, y1, rho) + quadrant(x1, y1, rho)
}

/// Area of the disk part with x > c: ρ² acos(c/ρ) − c √(ρ² − c²).
fn half_plane(c: f64, rho: f64) -> f64 {
    if c >= rho {
        0.0
    } else if c <= -rho {
        std::f64::consts::PI * rho * rho
    } else {
        rho * rho * (c / rho).acos() - c * (rho * rho - c * c).sqrt()
    }
}

/// Area of {x > a, y > b} ∩ disk(ρ).
fn quadrant(a: f64, b: f64, rho: f64) -> f64 {
    if a < 0.0 {
        return half_plane(b, rho) - quadrant(-a, b, rho);
    }
    if b < 0.0 {
        return half_plane(a, rho) - quadrant(a, -b, rho);
    }
    let r2 = rho * rho;
    if a * a + b * b >= r2 {
        return 0.0;
    }
    let xb = (r2 - b * b).sqrt();
    // ∫_a^{xb} (√(ρ² − x²) − b) dx with G(x) = ½ (x √(ρ² − x²) + ρ² asin(x/ρ)).
    let g =
        |x: f64| 0.5 * (x * (r2 - x * x).max(0.0).sqrt() + r2 * (x / rho).clamp(-1.0, 1.0).asin());
    g(xb) - g(a) - b * (xb - a)
}

/// 20-point Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_20, computed once).
fn gauss_legendre_20() -> &'static ([f64; 20], [f64; 20]) {
    static GL: OnceLock<([f64; 20], [f64; 20])> = OnceLock::new();
    GL.get_or_init(|| {
        const N: usize = 20;
        let mut x = [0.0; N];
        let mut w = [0.0; N];
        for i in 0..N {
            let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (N as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, z);
                for k in 2..=N {
                    let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = N as f64 * (z * p1 - p0) / (z * z - 1.0);
                let dz = p1 / dp;
                z -= dz;
                if dz.abs() < 1e-16 {
                    break;
                }
            }
            x[i] = z;
            w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
        }
        (x, w)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        let (x, w) = gauss_legendre_20();
        let s: f64 = w.iter().sum();
        assert!((s - 2.0).abs() < 1e-14);
        // Exact up to degree 39.
        let i38: f64 = x
            .iter()
            .zip(w)
            .map(|(x, w): (&f64, &f64)| w * x.powi(38))
            .sum();
        assert!((i38 - 2.0 / 39.0).abs() < 1e-14);
    }

    #[test]
    fn caps_octants_and_full_sphere() {
        let c = Vector3::new(0.3, -0.2, 0.1);
        let r = 0.5;
        let v = sphere_volume(r);
        let big = 10.0;
        // Cap above the plane z = c.z + h0: V = π h² (3r − h) / 3 with h = r − h0.
        for h0 in [-0.45, -0.2, 0.0, 0.1, 0.37, 0.499] {
            let lo = Vector3::new(-big, -big, c.z + h0);
            let hi = Vector3::new(big, big, big);
            let h = r - h0;
            let exact = PI * h * h * (3.0 * r - h) / 3.0;
            let got = sphere_box_volume(&c, r, &lo, &hi);
            assert!((got - exact).abs() < 1e-13 * v, "h0 {h0}: {got} vs {exact}");
        }
        // Octant: exactly V/8.
        let got = sphere_box_volume(&c, r, &c, &Vector3::new(big, big, big));
        assert!((got - v / 8.0).abs() < 1e-13 * v, "{got}");
        // Quarter (two planes through the centre).
        let lo = Vector3::new(c.x, c.y, -big);
        let got = sphere_box_volume(&c, r, &lo, &Vector3::new(big, big, big));
        assert!((got - v / 4.0).abs() < 1e-13 * v);
        // Fully inside.
        let got = sphere_box_volume(
            &c,
            r,
            &Vector3::new(-big, -big, -big),
            &Vector3::new(big, big, big),
        );
        assert_eq!(got, v);
        // Disjoint.
        assert_eq!(
            sphere_box_volume(
                &c,
                r,
                &Vector3::new(1.0, -big, -big),
                &Vector3::new(big, big, big)
            ),
            0.0
        );
    }
}
