//! Cell porosity, cell-mean particle velocity and cell-mean diameter (SPEC §1.1, §1.4).
//!
//! Models ([`PorosityModel`], chosen by name in the case file):
//!
//! * `centre`: each sphere's whole volume goes to the cell containing its centre (the
//!   dissertation's method; SPEC §1.1 evidence from Tables 6.1 and 7.4).
//! * `divided`: each sphere's volume is split across the cells it overlaps by the exact volume
//!   of the sphere–box intersection, in closed form: a box cutting the sphere along one axis
//!   is a slab, π [r² (z1 − z0) − (z1³ − z0³)/3]; otherwise the volume is ∫ A(z) dz with A the
//!   area of a disk ∩ rectangle by inclusion–exclusion of quadrant areas, and each quadrant's
//!   integral over z has an antiderivative of elementary functions ([`Slices`], written so
//!   that no digits are lost where a face touches the sphere). Tests: caps, octants, the
//!   pieces of random partitions summing to the sphere (1e-13), invariance under permuted and
//!   reflected axes (1e-14), and boxes checked to 40 digits. The part of a sphere outside the
//!   grid is not counted.
//!
//! Outputs per cell (SPEC §1.1): porosity n = 1 − V_s/V_cell clamped to [n_floor, 1] (n = 1 in
//! empty cells), volume-weighted mean particle velocity Ū_p = Σ V u / Σ V and volume-weighted
//! mean diameter (SPEC §1.4 [U]); zero in empty cells. Everything is written into a
//! caller-owned [`CellFields`]; nothing is allocated per call.
//!
//! To add a model: a new variant and its per-sphere volume distribution in [`PorosityModel::compute`].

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
/// (closed form, module header; within ~1e-15 of the sphere volume).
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
    // ∫ A(z) dz, A the disk ∩ rectangle area by inclusion–exclusion of quadrant areas,
    // each quadrant integrated in closed form.
    let s = Slices { r, z0, z1 };
    let v = s.quadrant(x0, y0) - s.quadrant(x1, y0) - s.quadrant(x0, y1) + s.quadrant(x1, y1);
    v.clamp(0.0, sphere_volume(r))
}

/// The ball of radius r about the origin between the heights z0 ≤ z1 (|z0|, |z1| ≤ r):
/// closed-form volumes of its parts beyond planes x = a, y = b.
///
/// With ρ(z)² = r² − z², the disk of radius ρ has area H(c) = ρ² acos(c/ρ) − c √(ρ² − c²)
/// beyond x = c ≥ 0 (|c| < ρ), and Q(a, b) = ½ [H(a) + H(b)] − πρ²/4 + a b in the quadrant
/// {x > a, y > b} for a, b ≥ 0 with a² + b² < ρ² (both from integrating √(ρ² − x²)).
/// Negative offsets follow by reflection: H(−c) = πρ² − H(c), Q(−a, b) = H(b) − Q(a, b).
/// Integrated over z (by parts: d acos(c/ρ)/dz = −c z / (ρ² √(k² − z²)), k² = r² − c²):
///
/// ∫ H dz = Φ_c(z) = (r² z − z³/3) acos(c/ρ) − (c/3)(k² + 2r²) asin(z/k) − (2c/3) z √(k² − z²)
///          + (2r³/3) atan2(c z, r √(k² − z²))   (c > 0; Φ_0 = π (r² z − z³/3)/2),
///
/// which gives the spherical cap π(2r³ − 3r²c + c³)/3 over −k ≤ z ≤ k (a unit test).
#[derive(Debug, Clone, Copy)]
struct Slices {
    r: f64,
    z0: f64,
    z1: f64,
}

impl Slices {
    /// ∫ π ρ(z)² dz over [za, zb] ⊂ [−r, r] (the disk's whole area).
    fn disks(&self, za: f64, zb: f64) -> f64 {
        let r2 = self.r * self.r;
        let f = |z: f64| r2 * z - z * z * z / 3.0;
        std::f64::consts::PI * (f(zb) - f(za))
    }

    /// ∫ H(c) dz over [za, zb] (the ball beyond x = c between the heights).
    fn beyond(&self, c: f64, za: f64, zb: f64) -> f64 {
        if c < 0.0 {
            return self.disks(za, zb) - self.beyond(-c, za, zb);
        }
        let r = self.r;
        if c >= r {
            return 0.0;
        }
        let k2 = r * r - c * c;
        let k = k2.sqrt();
        let (za, zb) = (za.max(-k), zb.min(k));
        if zb <= za {
            return 0.0;
        }
        if c == 0.0 {
            // H(0) = πρ²/2: half of every disk.
            return 0.5 * self.disks(za, zb);
        }
        // Φ as a function of z and s = √(k² − z²), with acos(c/ρ) = atan2(s, c) and
        // asin(z/k) = atan2(z, s): ∂Φ/∂s vanishes where s → 0 (z → ±k), so the rounding
        // of s near the ends of the range, where acos(c/ρ) of a separately rounded ρ
        // would lose half the digits, does not reach the result.
        let phi = |z: f64| {
            let s = ((k - z.abs()) * (k + z.abs())).max(0.0).sqrt();
            (r * r * z - z * z * z / 3.0) * s.atan2(c)
                - c / 3.0 * (k2 + 2.0 * r * r) * z.atan2(s)
                - 2.0 * c / 3.0 * z * s
                + 2.0 * r * r * r / 3.0 * (c * z).atan2(r * s)
        };
        phi(zb) - phi(za)
    }

    /// ∫ Q(a, b) dz over [z0, z1] (the ball in the quadrant x > a, y > b).
    fn quadrant(&self, a: f64, b: f64) -> f64 {
        let (za, zb) = (self.z0, self.z1);
        if a < 0.0 {
            return self.beyond(b, za, zb) - self.quadrant(-a, b);
        }
        if b < 0.0 {
            return self.beyond(a, za, zb) - self.quadrant(a, -b);
        }
        let zc2 = self.r * self.r - a * a - b * b;
        if zc2 <= 0.0 {
            return 0.0;
        }
        let zc = zc2.sqrt();
        let (za, zb) = (za.max(-zc), zb.min(zc));
        if zb <= za {
            return 0.0;
        }
        0.5 * (self.beyond(a, za, zb) + self.beyond(b, za, zb)) - 0.25 * self.disks(za, zb)
            + a * b * (zb - za)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The former quadrature of the general case (∫ A(z) dz split at the breakpoints,
    /// 20-point Gauss–Legendre per piece after z = a + (b − a)(3u² − 2u³); 1e-13 of the
    /// sphere volume where no edge or corner of the box passes near a pole of the sphere;
    /// up to 3e-9 of it where a face touches the sphere or an edge passes near a pole), a
    /// gross check of the closed form.
    fn quadrature_volume(
        centre: &Vector3<f64>,
        r: f64,
        lo: &Vector3<f64>,
        hi: &Vector3<f64>,
    ) -> f64 {
        let a = lo - centre;
        let b = hi - centre;
        if (0..3).any(|i| b[i] <= -r || a[i] >= r || b[i] <= a[i]) {
            return 0.0;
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
        quadrant(x0, y0, rho) - quadrant(x1, y0, rho) - quadrant(x0, y1, rho)
            + quadrant(x1, y1, rho)
    }

    /// Area of the disk part with x > c: ρ² acos(c/ρ) − c √(ρ² − c²).
    fn half_plane(c: f64, rho: f64) -> f64 {
        if c >= rho {
            0.0
        } else if c <= -rho {
            std::f64::consts::PI * rho * rho
        } else {
            // acos(c/ρ) as atan2(√((ρ − c)(ρ + c)), c): no lost digits where c → ρ.
            let s = ((rho - c) * (rho + c)).sqrt();
            rho * rho * s.atan2(c) - c * s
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
        let xb = ((rho - b) * (rho + b)).sqrt();
        // ∫_a^{xb} (√(ρ² − x²) − b) dx with G(x) = ½ (x √(ρ² − x²) + ρ² asin(x/ρ)).
        let g = |x: f64| {
            let s = ((rho - x) * (rho + x)).max(0.0).sqrt();
            0.5 * (x * s + r2 * x.atan2(s))
        };
        g(xb) - g(a) - b * (xb - a)
    }

    use std::sync::OnceLock;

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

    /// The closed form on seeded random boxes cutting the sphere along two or three axes
    /// (offsets anywhere in [−1.2 r, 1.2 r], also exactly 0, ±r and corners near the
    /// surface):
    ///
    /// * the same volume, to 1e-14 of the sphere's, for the box with its axes permuted or
    ///   reflected through the centre (z is integrated, x and y are not: a wrong term of the
    ///   z integral breaks this);
    /// * against the quadrature to 1e-8 of the sphere volume (a gross check: the quadrature
    ///   itself errs by up to 3e-9 where a box face touches the sphere or an edge passes
    ///   near a pole, and the closed form was right each time it was checked to 40 digits,
    ///   `closed_form_matches_40_digit_references`, or against the exact slab);
    /// * the pieces of the sphere over a random 4 × 4 × 4 partition of space summing to its
    ///   volume to 1e-13.
    #[test]
    fn closed_form_is_consistent_and_conserves_volume() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(20261220);
        let r = 0.5e-3;
        let v = sphere_volume(r);
        let special = [
            0.0,
            r,
            -r,
            0.5 * r,
            -std::f64::consts::FRAC_1_SQRT_2 * r,
            0.999 * r,
        ];
        let draw = |rng: &mut rand::rngs::StdRng| {
            if rng.gen_bool(0.2) {
                special[rng.gen_range(0..special.len())]
            } else {
                rng.gen_range(-1.2 * r..1.2 * r)
            }
        };
        let c = Vector3::new(1.0e-3, -2.0e-3, 0.5e-3);
        let vol = |a: [f64; 3], b: [f64; 3]| {
            sphere_box_volume(&c, r, &(c + Vector3::from(a)), &(c + Vector3::from(b)))
        };
        let (mut worst_sym, mut worst_quad) = (0.0f64, 0.0f64);
        for _ in 0..20_000 {
            let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
            for i in 0..3 {
                let (p, q) = (draw(&mut rng), draw(&mut rng));
                a[i] = p.min(q);
                // one side beyond the sphere, or both within reach
                b[i] = if rng.gen_bool(0.3) {
                    10.0 * r
                } else {
                    p.max(q)
                };
            }
            let got = vol(a, b);
            assert!((0.0..=v).contains(&got), "{got} for {a:?} {b:?}");
            let perm =
                |p: [usize; 3]| vol([a[p[0]], a[p[1]], a[p[2]]], [b[p[0]], b[p[1]], b[p[2]]]);
            for p in [[1, 2, 0], [2, 0, 1], [0, 2, 1], [2, 1, 0]] {
                let e = (perm(p) - got).abs() / v;
                worst_sym = worst_sym.max(e);
                assert!(e < 1e-14, "axes {p:?}: {e:e} for {a:?} {b:?}");
            }
            let e = (vol(b.map(|x| -x), a.map(|x| -x)) - got).abs() / v;
            worst_sym = worst_sym.max(e);
            assert!(e < 1e-14, "reflected: {e:e} for {a:?} {b:?}");
            let want = quadrature_volume(&c, r, &(c + Vector3::from(a)), &(c + Vector3::from(b)));
            let e = (got - want).abs() / v;
            worst_quad = worst_quad.max(e);
            assert!(
                e < 1e-8,
                "{got} vs quadrature {want} ({e:e}) for {a:?} {b:?}"
            );
        }
        eprintln!(
            "closed form: permuted/reflected worst {worst_sym:e}, against the quadrature \
             worst {worst_quad:e} of the sphere volume"
        );
        for _ in 0..500 {
            let mut cuts = [[0.0; 3]; 3];
            for axis in &mut cuts {
                for x in axis.iter_mut() {
                    *x = draw(&mut rng);
                }
                axis.sort_by(f64::total_cmp);
            }
            let edges = |k: usize| {
                let mut e = vec![-10.0 * r];
                e.extend(cuts[k]);
                e.push(10.0 * r);
                e
            };
            let (ex, ey, ez) = (edges(0), edges(1), edges(2));
            let mut total = 0.0;
            for i in 0..4 {
                for j in 0..4 {
                    for k in 0..4 {
                        total += vol([ex[i], ey[j], ez[k]], [ex[i + 1], ey[j + 1], ez[k + 1]]);
                    }
                }
            }
            assert!((total - v).abs() < 1e-13 * v, "{total} vs {v} for {cuts:?}");
        }
    }

    /// Three boxes where the former quadrature errs by 4.2e-11, 2.4e-11 and 1.5e-10 of the sphere
    /// volume (an edge near a pole), against their volumes computed independently to 40
    /// digits (an adaptive quadrature of the chord length over x, then over z between the
    /// breakpoints, mpmath 1.3; given here to f64 precision): the closed form is within 1e-14
    /// relative.
    #[test]
    fn closed_form_matches_40_digit_references() {
        let c = Vector3::new(1.0e-3, -2.0e-3, 0.5e-3);
        let r = 0.5e-3;
        for (lo, hi, want) in [
            (
                [
                    0.0012822981617763487,
                    -0.002357101968430268,
                    0.00013154534929840818,
                ],
                [0.0013115333456922586, 0.003, 0.001],
                1.430_970_586_220_782_3e-11,
            ),
            (
                [0.00101481402646245, -0.0024138474044519105, 0.00014645],
                [0.006, -0.0020040582145079908, 0.0055],
                1.116_054_309_875_638_6e-10,
            ),
            (
                [0.0009798703190614093, -0.0024980765991589734, 0.0],
                [0.006, -0.0015, 0.0055],
                2.775_957_269_302_878_3e-10,
            ),
        ] {
            let got = sphere_box_volume(&c, r, &Vector3::from(lo), &Vector3::from(hi));
            assert!((got - want).abs() < 1e-14 * want, "{got:e} vs {want:e}");
        }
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
