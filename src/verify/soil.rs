//! Soil-mechanics references of the 1D column (SPEC §4.3, dissertation Ch. 6).
//!
//! Owns the closed-form laws the coupled 1D runs are checked against:
//!
//! * Ergun pressure drop (Eq. 6.11), hydraulic gradient (6.12), permeability from Ergun (6.13)
//!   and Kozeny–Carman (6.14);
//! * the quick condition: buoyant weight per area, critical superficial velocity (Ergun Δp equal
//!   to the buoyant weight per area, solved exactly as a quadratic in u*) and critical gradient;
//! * chain compressibility: self-weight settlement, m_v from Eqs. 6.16–6.18 and the exact chain
//!   formula m_v = (N+1)A/(k H0), C_v (6.15), T_v (6.19);
//! * Terzaghi consolidation p(ζ,t)/P0 and U_z(T_v) (Eq. 6.21);
//! * the upward-seepage transient of SPEC §4.3(a): p(ζ,t), p_bottom/Δp and s(t)/s_∞;
//! * chain uplift (N+1)·A·Δp/(2k) and chain settlement N·F/k (SPEC §3.2(c), §4.3(b));
//! * a Crank–Nicolson finite-difference solver of the same diffusion PDE ∂p/∂t = C_v ∂²p/∂ζ²
//!   (drained top, no-flux or flux bottom) to check the series.
//!
//! ζ is the depth below the drained column top, H the drainage length; M = (2m+1)π/2. All
//! series are summed until M²T_v > 40 (remaining terms < e⁻⁴⁰ ≈ 4e-18 relative; at most 1e5
//! terms, which only truncates T_v < 4e-9); T_v = 0 returns the exact initial value. Units: SI (Pa, m, s, m/s, m²/N, m²/s).
//!
//! To add a law: a pure function with its equation number and units, and a test in
//! `tests/verify_soil.rs` against a SPEC [C] number.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::{require_positive, VerifyError};

/// Parameters of the 1D column (Table 6.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ColumnParams {
    /// Number of particles N.
    pub n_particles: usize,
    /// Particle diameter d [m].
    pub d: f64,
    /// Particle density ρ_s [kg/m³].
    pub rho_s: f64,
    /// Water density ρ_w [kg/m³].
    pub rho_w: f64,
    /// Dynamic viscosity μ [Pa s].
    pub mu: f64,
    /// Gravity magnitude g [m/s²].
    pub g: f64,
    /// Column cross-section A [m²].
    pub area: f64,
    /// Column height H0 [m].
    pub height: f64,
    /// Contact stiffness k_n [N/m].
    pub k_n: f64,
    /// Porosity n.
    pub porosity: f64,
}

impl ColumnParams {
    /// Table 6.1 with the cell porosity n = 1 − π/6 (= 0.4764) and H0 = 0.1 m.
    pub fn table_6_1() -> Self {
        ColumnParams {
            n_particles: 100,
            d: 1.0e-3,
            rho_s: 2650.0,
            rho_w: 1000.0,
            mu: 0.984e-3,
            g: 9.80665,
            area: 1.0e-6,
            height: 0.1,
            k_n: 100.0,
            porosity: 1.0 - PI / 6.0,
        }
    }

    /// Particle volume V_p = π d³/6 [m³].
    pub fn particle_volume(&self) -> f64 {
        PI * self.d.powi(3) / 6.0
    }

    /// Buoyant weight of one particle W′ = (ρ_s − ρ_w) g V_p [N].
    pub fn buoyant_weight(&self) -> f64 {
        (self.rho_s - self.rho_w) * self.g * self.particle_volume()
    }

    /// Validate the parameters (all positive, 0 < n < 1, ρ_s > ρ_w).
    pub fn validate(&self) -> Result<(), VerifyError> {
        for (name, v) in [
            ("d", self.d),
            ("rho_s", self.rho_s),
            ("rho_w", self.rho_w),
            ("mu", self.mu),
            ("g", self.g),
            ("area", self.area),
            ("height", self.height),
            ("k_n", self.k_n),
            ("n_particles", self.n_particles as f64),
        ] {
            require_positive(name, v)?;
        }
        if !(self.porosity > 0.0 && self.porosity < 1.0) {
            return Err(VerifyError::InvalidParameter {
                name: "porosity",
                value: self.porosity,
                reason: "must lie in (0, 1)",
            });
        }
        if self.rho_s <= self.rho_w {
            return Err(VerifyError::InvalidParameter {
                name: "rho_s",
                value: self.rho_s,
                reason: "must exceed rho_w",
            });
        }
        Ok(())
    }
}

/// Ergun pressure gradient Δp/H [Pa/m] (Eq. 6.11):
/// 150 μ (1−n)² u*/(n³ d²) + 1.75 ρ (1−n) u*²/(n³ d).
pub fn ergun_gradient(u_star: f64, n: f64, d: f64, mu: f64, rho: f64) -> f64 {
    let s = 1.0 - n;
    150.0 * mu * s * s * u_star / (n.powi(3) * d * d)
        + 1.75 * rho * s * u_star * u_star.abs() / (n.powi(3) * d)
}

/// Ergun pressure drop Δp [Pa] over a bed of height `h` (Eq. 6.11).
pub fn ergun_pressure_drop(u_star: f64, n: f64, d: f64, mu: f64, rho: f64, h: f64) -> f64 {
    ergun_gradient(u_star, n, d, mu, rho) * h
}

/// Hydraulic gradient i = Δp/(ρ_w g H) [-] (Eq. 6.12).
pub fn hydraulic_gradient(dp: f64, rho_w: f64, g: f64, h: f64) -> f64 {
    dp / (rho_w * g * h)
}

/// Permeability from Ergun k_p = u*/i = ρ g d² n³ / [150 μ (1−n)² + 1.75 ρ d (1−n) u*] [m/s]
/// (Eq. 6.13 = 7.10).
pub fn permeability_ergun(u_star: f64, n: f64, d: f64, mu: f64, rho: f64, g: f64) -> f64 {
    let s = 1.0 - n;
    rho * g * d * d * n.powi(3) / (150.0 * mu * s * s + 1.75 * rho * d * s * u_star.abs())
}

/// Kozeny–Carman permeability k_p = ρ g d² n³/(150 μ (1−n)²) [m/s] (Eq. 6.14 = 7.11):
/// the viscous limit of Ergun. SPEC §4.4: 0.01715 m/s at n = 0.437 and 0.00734 m/s at
/// n = 0.359 (d = 1 mm, μ = 1.004e-3 Pa s, water, g = 9.81).
pub fn permeability_kozeny_carman(n: f64, d: f64, mu: f64, rho: f64, g: f64) -> f64 {
    permeability_ergun(0.0, n, d, mu, rho, g)
}

/// Flow-net discharge per metre of width q = k_p h_L n_f/n_d [m³/s/m] (Eq. 7.1): k_p the
/// permeability [m/s], h_L the head loss [m], n_f flow channels and n_d equipotential drops
/// (SPEC §4.4: 4/9 under the sheet pile, erratum SPEC §6 item 2).
pub fn flow_net_discharge(k_p: f64, h_l: f64, n_f: f64, n_d: f64) -> f64 {
    k_p * h_l * n_f / n_d
}

/// Buoyant weight of the solids per unit area Δp_c = (ρ_s − ρ_w) g N V_p / A [Pa]
/// (SPEC §4.3(a), the quick-condition pressure drop).
pub fn buoyant_weight_per_area(
    n_particles: usize,
    v_p: f64,
    rho_s: f64,
    rho_w: f64,
    g: f64,
    area: f64,
) -> f64 {
    (rho_s - rho_w) * g * n_particles as f64 * v_p / area
}

/// Critical (quick) superficial velocity [m/s]: the positive root of
/// Ergun(u*)·H = Δp_c, i.e. a u*² + b u* = Δp_c/H with a = 1.75ρ(1−n)/(n³d),
/// b = 150μ(1−n)²/(n³d²) (SPEC §4.3(a)).
pub fn critical_superficial_velocity(n: f64, d: f64, mu: f64, rho: f64, h: f64, dp_c: f64) -> f64 {
    let s = 1.0 - n;
    let a = 1.75 * rho * s / (n.powi(3) * d);
    let b = 150.0 * mu * s * s / (n.powi(3) * d * d);
    let c = dp_c / h;
    // Stable form of (−b + √(b² + 4ac)) / (2a).
    2.0 * c / (b + (b * b + 4.0 * a * c).sqrt())
}

/// Height of a column of N spheres of volume V_p with cross-section A at porosity n:
/// H = N V_p / ((1 − n) A) [m] (0.1 m at n = 1 − π/6, 0.0990 m at the analytical n = 0.4713).
pub fn column_height(n_particles: usize, v_p: f64, area: f64, n: f64) -> f64 {
    n_particles as f64 * v_p / ((1.0 - n) * area)
}

/// Critical hydraulic gradient i_c = (ρ_s/ρ_w − 1)(1 − n) [-] (SPEC §4.3(a), Eq. 7.13;
/// SPEC §4.4: 0.93 at n = 0.437 and 1.06 at n = 0.359 for ρ_s = 2650 kg/m³).
pub fn critical_gradient(rho_s: f64, rho_w: f64, n: f64) -> f64 {
    (rho_s / rho_w - 1.0) * (1.0 - n)
}

/// Self-weight settlement of the top sphere of a single-file chain of N spheres on springs k:
/// δ = N(N+1)/2 · W′/k [m] (SPEC §4.3 initial state, Eq. 6.17 numerator).
pub fn chain_self_weight_settlement(n_particles: usize, buoyant_weight: f64, k: f64) -> f64 {
    let n = n_particles as f64;
    n * (n + 1.0) / 2.0 * buoyant_weight / k
}

/// m_v = ε_v/σ_v [m²/N] from a settlement δ (Eqs. 6.16–6.18): ε_v = δ/H0 and the mean effective
/// stress σ_v = (1−n)(ρ_s − ρ_w) g H0 / 2.
pub fn mv_from_settlement(settlement: f64, h0: f64, n: f64, rho_s: f64, rho_w: f64, g: f64) -> f64 {
    let eps_v = settlement / h0;
    let sigma_v = (1.0 - n) * (rho_s - rho_w) * g * h0 / 2.0;
    eps_v / sigma_v
}

/// Exact chain value m_v = (N+1) A/(k H0) [m²/N] (SPEC §4.3, = 1.01e-5 for Table 6.1).
pub fn mv_chain(n_particles: usize, k: f64, area: f64, h0: f64) -> f64 {
    (n_particles as f64 + 1.0) * area / (k * h0)
}

/// Coefficient of consolidation C_v = k_p/(ρ_w g m_v) [m²/s] (Eq. 6.15).
pub fn consolidation_coefficient(k_p: f64, rho_w: f64, g: f64, m_v: f64) -> f64 {
    k_p / (rho_w * g * m_v)
}

/// Time factor T_v = C_v t / H² [-] (Eq. 6.19).
pub fn time_factor(cv: f64, t: f64, h: f64) -> f64 {
    cv * t / (h * h)
}

/// Most terms of a series. M²T > 40 needs about √(40/T)/π terms, so the cap only acts for
/// T < 4e-9, where the solution differs from the initial state only in a boundary layer of
/// width ~√T·H < 1e-4·H; the truncated sum is used there.
const MAX_TERMS: usize = 100_000;

/// Sum Σ_m f(M) e^{−M² T} over M = (2m+1)π/2 until M²T > 40 (at most [`MAX_TERMS`] terms).
fn series(tv: f64, f: impl Fn(usize, f64) -> f64) -> f64 {
    let mut sum = 0.0;
    let mut m = 0usize;
    loop {
        let big_m = (2 * m + 1) as f64 * PI / 2.0;
        let e = big_m * big_m * tv;
        sum += f(m, big_m) * (-e).exp();
        if e > 40.0 || m + 1 >= MAX_TERMS {
            break;
        }
        m += 1;
    }
    sum
}

fn alt(m: usize) -> f64 {
    if m % 2 == 0 {
        1.0
    } else {
        -1.0
    }
}

/// Terzaghi excess pressure p(ζ,t)/P0 = Σ (2/M) sin(Mζ/H) e^{−M²T_v} (Eq. 6.21), with
/// ζ/H ∈ [0, 1]; T_v = 0 gives the initial condition (1 for ζ > 0, 0 at the drained top).
pub fn terzaghi_pressure(zeta_over_h: f64, tv: f64) -> f64 {
    if tv <= 0.0 {
        return if zeta_over_h > 0.0 { 1.0 } else { 0.0 };
    }
    series(tv, |_, big_m| 2.0 / big_m * (big_m * zeta_over_h).sin())
}

/// Terzaghi average degree of consolidation U_z = 1 − Σ (2/M²) e^{−M²T_v} (Eq. 6.21).
pub fn terzaghi_degree(tv: f64) -> f64 {
    if tv <= 0.0 {
        return 0.0;
    }
    1.0 - series(tv, |_, big_m| 2.0 / (big_m * big_m))
}

/// Seepage transient (SPEC §4.3(a)), p(ζ,t)/Δp with Δp = G H the steady bottom pressure:
/// ζ/H − Σ (2(−1)^m/M²) sin(Mζ/H) e^{−M²T_v}.
pub fn seepage_pressure_fraction(zeta_over_h: f64, tv: f64) -> f64 {
    if tv <= 0.0 {
        return 0.0;
    }
    zeta_over_h
        - series(tv, |m, big_m| {
            2.0 * alt(m) / (big_m * big_m) * (big_m * zeta_over_h).sin()
        })
}

/// Seepage transient bottom pressure p(H,t)/Δp = 1 − Σ (2/M²) e^{−M²T_v} (the same function as
/// [`terzaghi_degree`]).
pub fn seepage_bottom_fraction(tv: f64) -> f64 {
    terzaghi_degree(tv)
}

/// Seepage transient uplift s(t)/s_∞ = 1 − 4 Σ (−1)^m M⁻³ e^{−M²T_v} (SPEC §4.3(a)).
pub fn seepage_uplift_fraction(tv: f64) -> f64 {
    if tv <= 0.0 {
        return 0.0;
    }
    1.0 - 4.0 * series(tv, |m, big_m| alt(m) / big_m.powi(3))
}

/// Final seepage uplift of a continuum column s_∞ = m_v Δp H/2 [m] (SPEC §4.3(a)).
pub fn seepage_final_uplift(m_v: f64, dp: f64, h: f64) -> f64 {
    m_v * dp * h / 2.0
}

/// Uplift of a single-file chain of N spheres (contact stiffness k, cross-section A) under a
/// uniform upward seepage force with base excess pressure Δp: (N+1)·A·Δp/(2k) [m]
/// (SPEC §3.2(c), §4.3(a)).
pub fn chain_uplift(n_particles: usize, area: f64, dp: f64, k: f64) -> f64 {
    (n_particles as f64 + 1.0) * area * dp / (2.0 * k)
}

/// Settlement of a single-file chain of N spheres under a force F on the top sphere: N·F/k [m]
/// (SPEC §4.3(b)).
pub fn chain_settlement(n_particles: usize, force: f64, k: f64) -> f64 {
    n_particles as f64 * force / k
}

/// Bottom boundary of the 1D diffusion problem (the top ζ = 0 is always drained, p = 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BottomBoundary {
    /// Impermeable: ∂p/∂ζ = 0 (consolidation, Eqs. 6.24–6.25).
    NoFlux,
    /// Prescribed gradient ∂p/∂ζ = G [Pa/m] (seepage inlet, G = ρ_w g u*/k_p).
    Gradient { g: f64 },
}

/// Crank–Nicolson solution of ∂p/∂t = C_v ∂²p/∂ζ² on ζ ∈ [0, H] with p(0) = 0, the given bottom
/// condition and the uniform initial value `p_init` (at ζ > 0), after `steps` steps of `dt`.
/// Returns the nodal values at ζ_j = j H / n_cells, j = 0..=n_cells.
///
/// Second order in space and time. The jump between p(0) = 0 and p_init makes plain CN ring, so
/// the first two steps are replaced by four backward-Euler half steps (Rannacher start-up), which
/// keeps second-order convergence.
pub fn crank_nicolson(
    cv: f64,
    h: f64,
    n_cells: usize,
    p_init: f64,
    bottom: BottomBoundary,
    dt: f64,
    steps: usize,
) -> Result<Vec<f64>, VerifyError> {
    require_positive("cv", cv)?;
    require_positive("h", h)?;
    require_positive("dt", dt)?;
    if n_cells < 2 {
        return Err(VerifyError::InvalidParameter {
            name: "n_cells",
            value: n_cells as f64,
            reason: "must be >= 2",
        });
    }
    let dz = h / n_cells as f64;
    let n = n_cells; // unknowns j = 1..=n
    let mut p = vec![p_init; n + 1];
    p[0] = 0.0;
    let grad = match bottom {
        BottomBoundary::NoFlux => 0.0,
        BottomBoundary::Gradient { g } => g,
    };
    let mut sub = vec![0.0; n];
    let mut diag = vec![0.0; n];
    let mut sup = vec![0.0; n];
    let mut rhs = vec![0.0; n];
    // θ-scheme step: (p' − p)/dt = C_v [θ L p' + (1−θ) L p] with ghost p_{n+1} = p_{n−1} + 2 dz G.
    let mut step = |p: &mut Vec<f64>, dt: f64, theta: f64| {
        let r = cv * dt / (dz * dz);
        for row in 0..n {
            let j = row + 1;
            let lap = if j < n {
                p[j - 1] - 2.0 * p[j] + p[j + 1]
            } else {
                2.0 * p[j - 1] - 2.0 * p[j] + 2.0 * dz * grad
            };
            rhs[row] = p[j] + (1.0 - theta) * r * lap;
            diag[row] = 1.0 + 2.0 * theta * r;
            sub[row] = -theta * r;
            sup[row] = -theta * r;
            if j == n {
                sub[row] = -2.0 * theta * r;
                rhs[row] += theta * r * 2.0 * dz * grad;
            }
        }
        // p_0 = 0 (Dirichlet) contributes nothing to row 0.
        thomas(&sub, &mut diag, &sup, &mut rhs);
        p[1..].copy_from_slice(&rhs);
    };
    let startup = steps.min(2);
    for _ in 0..2 * startup {
        step(&mut p, 0.5 * dt, 1.0);
    }
    for _ in startup..steps {
        step(&mut p, dt, 0.5);
    }
    Ok(p)
}

/// Thomas algorithm for a tridiagonal system (solution returned in `rhs`; `diag` is destroyed).
fn thomas(sub: &[f64], diag: &mut [f64], sup: &[f64], rhs: &mut [f64]) {
    let n = diag.len();
    for i in 1..n {
        let w = sub[i] / diag[i - 1];
        diag[i] -= w * sup[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    rhs[n - 1] /= diag[n - 1];
    for i in (0..n - 1).rev() {
        rhs[i] = (rhs[i] - sup[i] * rhs[i + 1]) / diag[i];
    }
}

/// Mean of nodal values over [0, H] by the trapezoidal rule (e.g. U_z = 1 − mean(p)/P0).
pub fn trapezoid_mean(values: &[f64]) -> f64 {
    let n = values.len();
    if n < 2 {
        return values.first().copied().unwrap_or(0.0);
    }
    let inner: f64 = values[1..n - 1].iter().sum();
    (inner + 0.5 * (values[0] + values[n - 1])) / (n - 1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SPEC §4.4 evidence: Kozeny–Carman with d = 1 mm, μ = 1.004e-3 Pa s, ρ_w = 1000, g = 9.81.
    #[test]
    fn kozeny_carman_reproduces_the_sheet_pile_permeabilities() {
        let k = |n| permeability_kozeny_carman(n, 1.0e-3, 1.004e-3, 1000.0, 9.81);
        assert!((k(0.437) - 0.01715).abs() < 0.5e-5, "{}", k(0.437));
        assert!((k(0.359) - 0.00734).abs() < 0.5e-5, "{}", k(0.359));
        // The printed 0.00738 corresponds to n = 0.3595, the printed 0.0159 to n = 0.430.
        assert!((k(0.3595) - 0.00738).abs() < 0.5e-5, "{}", k(0.3595));
        assert!((k(0.430) - 0.0159).abs() < 0.5e-4, "{}", k(0.430));
    }

    /// SPEC §4.4, Eq. 7.13: i_c = 0.93 at n = 0.437 and 1.06 at n = 0.359.
    #[test]
    fn critical_gradient_of_the_sheet_pile_porosities() {
        let ic = |n| critical_gradient(2650.0, 1000.0, n);
        assert!((ic(0.437) - 0.93).abs() < 0.005, "{}", ic(0.437));
        assert!((ic(0.359) - 1.06).abs() < 0.005, "{}", ic(0.359));
    }

    /// SPEC §4.4 erratum: 0.0159 · 0.0204 · 4/9 = 1.44e-4 m³/s/m (the printed 1.43e-4 to
    /// rounding), 4/8 gives 1.62e-4.
    #[test]
    fn flow_net_discharge_of_the_erratum() {
        assert!((flow_net_discharge(0.0159, 0.0204, 4.0, 9.0) - 1.44e-4).abs() < 0.005e-4);
        assert!((flow_net_discharge(0.0159, 0.0204, 4.0, 8.0) - 1.62e-4).abs() < 0.005e-4);
        let h_l = 200.0 / (1000.0 * 9.81);
        assert!((flow_net_discharge(0.0159, h_l, 4.0, 9.0) - 1.441e-4).abs() < 0.0005e-4);
    }
}
