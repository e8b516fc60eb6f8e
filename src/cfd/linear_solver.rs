//! Sparse linear solvers on OpenFOAM's LDU matrix format.
//!
//! Owns the matrix storage convention and the Krylov solvers of the fluid step:
//!
//! * [`LduAddressing`]: one entry per matrix face, `l[f] < u[f]`, faces in upper-triangular
//!   order (ascending `l`, then ascending `u`); [`LduMatrix`] holds `diag` per cell and, per
//!   face, `upper` (coefficient of `x[u]` in row `l`) and `lower` (coefficient of `x[l]` in row `u`).
//! * [`Pcg`]: preconditioned conjugate gradients for the symmetric positive-definite pressure
//!   equation (OpenFOAM `PCG`), [`PBiCgStab`]: preconditioned BiCGStab for the asymmetric
//!   momentum equation (OpenFOAM `PBiCGStab`). Both follow OpenFOAM's iteration, stopping
//!   test and normalised residual
//!   `Σ|b − Ax| / (Σ|Ax − Ax̄| + Σ|b − Ax̄| + 1e-20)` with x̄ the mean of the initial guess
//!   (OpenFOAM `lduMatrix::solver::normFactor`). A solve stops when the residual is below
//!   `tolerance` or below `rel_tol` × the initial residual, or after `max_iterations`.
//! * Preconditioners ([`Preconditioner`]): DIC (symmetric) / DILU (asymmetric) diagonal
//!   incomplete factorisations, Jacobi, none.
//!
//! Workspaces are sized once at construction; `solve` does not allocate. To add a solver,
//! give it a struct with its work vectors and a `solve(&mut self, &LduMatrix, x, b, controls)`
//! returning a [`SolverPerformance`].

// Numerical kernels loop over several parallel per-cell / per-face arrays by index.
#![allow(clippy::needless_range_loop)]

pub use crate::cfd::config::{Preconditioner, SolverControls};

/// Below this a scalar product is treated as zero (OpenFOAM `solverPerformance::vsmall_`).
const VSMALL: f64 = 1e-300;
/// Added to the normalisation factor (OpenFOAM `solverPerformance::small_`).
const SMALL: f64 = 1e-20;

/// Face-to-cell addressing of an LDU matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct LduAddressing {
    n_cells: usize,
    l: Vec<usize>,
    u: Vec<usize>,
}

impl LduAddressing {
    /// Addressing of `n_cells` rows with off-diagonal pairs (`l[f]`, `u[f]`).
    ///
    /// # Panics
    /// Unless every `l[f] < u[f] < n_cells` and the faces are in upper-triangular order.
    pub fn new(n_cells: usize, l: Vec<usize>, u: Vec<usize>) -> Self {
        assert_eq!(l.len(), u.len());
        for f in 0..l.len() {
            assert!(l[f] < u[f] && u[f] < n_cells, "face {f}: need l < u < n");
            if f > 0 {
                assert!(
                    l[f - 1] < l[f] || (l[f - 1] == l[f] && u[f - 1] < u[f]),
                    "faces must be in upper-triangular order"
                );
            }
        }
        LduAddressing { n_cells, l, u }
    }

    /// Number of rows.
    pub fn n_cells(&self) -> usize {
        self.n_cells
    }

    /// Number of off-diagonal pairs.
    pub fn n_faces(&self) -> usize {
        self.l.len()
    }

    /// Lower (row) addresses.
    pub fn lower_addr(&self) -> &[usize] {
        &self.l
    }

    /// Upper (column) addresses.
    pub fn upper_addr(&self) -> &[usize] {
        &self.u
    }
}

/// A matrix in LDU form, borrowing its coefficient arrays. For a symmetric matrix pass the
/// same slice as `upper` and `lower`.
#[derive(Debug, Clone, Copy)]
pub struct LduMatrix<'a> {
    /// Addressing.
    pub addr: &'a LduAddressing,
    /// Diagonal, per cell.
    pub diag: &'a [f64],
    /// Coefficient of `x[u[f]]` in row `l[f]`.
    pub upper: &'a [f64],
    /// Coefficient of `x[l[f]]` in row `u[f]`.
    pub lower: &'a [f64],
}

impl LduMatrix<'_> {
    /// y = A x.
    pub fn amul(&self, x: &[f64], y: &mut [f64]) {
        for ((y, d), x) in y.iter_mut().zip(self.diag).zip(x) {
            *y = d * x;
        }
        let faces = self.addr.l.iter().zip(&self.addr.u);
        for ((&l, &u), (lo, up)) in faces.zip(self.lower.iter().zip(self.upper)) {
            y[u] += lo * x[l];
            y[l] += up * x[u];
        }
    }

    /// y = row sums of A.
    pub fn sum_rows(&self, y: &mut [f64]) {
        y.copy_from_slice(self.diag);
        let (l, u) = (&self.addr.l, &self.addr.u);
        for f in 0..l.len() {
            y[u[f]] += self.lower[f];
            y[l[f]] += self.upper[f];
        }
    }

    /// Dense copy (for tests and small diagnostics).
    pub fn to_dense(&self) -> nalgebra::DMatrix<f64> {
        let n = self.diag.len();
        let mut m = nalgebra::DMatrix::zeros(n, n);
        for c in 0..n {
            m[(c, c)] = self.diag[c];
        }
        for f in 0..self.addr.l.len() {
            m[(self.addr.l[f], self.addr.u[f])] += self.upper[f];
            m[(self.addr.u[f], self.addr.l[f])] += self.lower[f];
        }
        m
    }
}

/// Outcome of one linear solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SolverPerformance {
    /// Normalised residual of the initial guess.
    pub initial_residual: f64,
    /// Normalised residual at exit.
    pub final_residual: f64,
    /// Iterations done.
    pub iterations: usize,
    /// Whether the tolerance test was met.
    pub converged: bool,
    /// Whether the iteration broke down on a vanishing scalar product.
    pub singular: bool,
    /// The normalisation factor used (so that Σ|b − Ax| = final_residual × norm_factor).
    pub norm_factor: f64,
}

impl SolverPerformance {
    fn check_convergence(&mut self, c: &SolverControls) -> bool {
        self.converged = self.final_residual < c.tolerance
            || (c.rel_tol > SMALL && self.final_residual < c.rel_tol * self.initial_residual);
        self.converged
    }
}

/// Preconditioner state: reciprocal of the factorised diagonal and, for the incomplete
/// factorisations, the sweep coefficients rD[u]·lower and rD[l]·upper per face.
#[derive(Debug, Clone)]
struct Precon {
    kind: Preconditioner,
    r_d: Vec<f64>,
    fwd: Vec<f64>,
    bwd: Vec<f64>,
}

impl Precon {
    fn new(addr: &LduAddressing, kind: Preconditioner) -> Self {
        let nf = if kind == Preconditioner::Incomplete {
            addr.n_faces()
        } else {
            0
        };
        Precon {
            kind,
            r_d: vec![0.0; addr.n_cells()],
            fwd: vec![0.0; nf],
            bwd: vec![0.0; nf],
        }
    }

    /// Factorise. DIC/DILU: rD[u] −= upper·lower/rD[l] in face order, then invert
    /// (OpenFOAM `DICPreconditioner` / `DILUPreconditioner::calcReciprocalD`).
    fn setup(&mut self, m: &LduMatrix) {
        match self.kind {
            Preconditioner::None => {}
            Preconditioner::Jacobi => {
                for (r, d) in self.r_d.iter_mut().zip(m.diag) {
                    *r = 1.0 / d;
                }
            }
            Preconditioner::Incomplete => {
                self.r_d.copy_from_slice(m.diag);
                let (l, u) = (&m.addr.l, &m.addr.u);
                for f in 0..l.len() {
                    self.r_d[u[f]] -= m.upper[f] * m.lower[f] / self.r_d[l[f]];
                }
                for r in self.r_d.iter_mut() {
                    *r = 1.0 / *r;
                }
                for f in 0..l.len() {
                    self.fwd[f] = self.r_d[u[f]] * m.lower[f];
                    self.bwd[f] = self.r_d[l[f]] * m.upper[f];
                }
            }
        }
    }

    /// w = M⁻¹ r: w = rD·r, then the forward sweep w[u] −= rD[u]·lower·w[l] and the
    /// backward sweep w[l] −= rD[l]·upper·w[u].
    fn apply(&self, m: &LduMatrix, r: &[f64], w: &mut [f64]) {
        match self.kind {
            Preconditioner::None => w.copy_from_slice(r),
            Preconditioner::Jacobi => {
                for ((w, rd), r) in w.iter_mut().zip(&self.r_d).zip(r) {
                    *w = rd * r;
                }
            }
            Preconditioner::Incomplete => {
                for ((w, rd), r) in w.iter_mut().zip(&self.r_d).zip(r) {
                    *w = rd * r;
                }
                let (l, u) = (&m.addr.l, &m.addr.u);
                for ((&l, &u), c) in l.iter().zip(u).zip(&self.fwd) {
                    w[u] -= c * w[l];
                }
                for ((&l, &u), c) in l.iter().zip(u).zip(&self.bwd).rev() {
                    w[l] -= c * w[u];
                }
            }
        }
    }
}

fn sum_mag(x: &[f64]) -> f64 {
    x.iter().map(|v| v.abs()).sum()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// OpenFOAM's normalisation factor; `ax` = A x, `tmp` is scratch.
fn norm_factor(m: &LduMatrix, x: &[f64], b: &[f64], ax: &[f64], tmp: &mut [f64]) -> f64 {
    let n = x.len().max(1) as f64;
    let x_ref = x.iter().sum::<f64>() / n;
    m.sum_rows(tmp);
    let mut s = 0.0;
    for c in 0..x.len() {
        let a_ref = tmp[c] * x_ref;
        s += (ax[c] - a_ref).abs() + (b[c] - a_ref).abs();
    }
    s + SMALL
}

/// Preconditioned conjugate gradients (OpenFOAM `PCG`) for symmetric positive-definite
/// matrices (`upper` == `lower`).
#[derive(Debug, Clone)]
pub struct Pcg {
    precon: Precon,
    w: Vec<f64>,
    r: Vec<f64>,
    p: Vec<f64>,
}

impl Pcg {
    /// Workspace for matrices with addressing `addr`.
    pub fn new(addr: &LduAddressing, preconditioner: Preconditioner) -> Self {
        let n = addr.n_cells();
        Pcg {
            precon: Precon::new(addr, preconditioner),
            w: vec![0.0; n],
            r: vec![0.0; n],
            p: vec![0.0; n],
        }
    }

    /// Solve A x = b starting from `x`.
    pub fn solve(
        &mut self,
        m: &LduMatrix,
        x: &mut [f64],
        b: &[f64],
        controls: &SolverControls,
    ) -> SolverPerformance {
        let n = x.len();
        assert!(b.len() == n && m.diag.len() == n && self.r.len() == n);
        let mut perf = SolverPerformance::default();
        m.amul(x, &mut self.w);
        for c in 0..n {
            self.r[c] = b[c] - self.w[c];
        }
        let nf = norm_factor(m, x, b, &self.w, &mut self.p);
        perf.norm_factor = nf;
        perf.initial_residual = sum_mag(&self.r) / nf;
        perf.final_residual = perf.initial_residual;
        if perf.check_convergence(controls) {
            return perf;
        }
        self.precon.setup(m);
        let mut w_r = 0.0;
        loop {
            let w_r_old = w_r;
            self.precon.apply(m, &self.r, &mut self.w);
            w_r = dot(&self.w, &self.r);
            if perf.iterations == 0 {
                self.p.copy_from_slice(&self.w);
            } else {
                let beta = w_r / w_r_old;
                for (p, w) in self.p.iter_mut().zip(&self.w) {
                    *p = w + beta * *p;
                }
            }
            m.amul(&self.p, &mut self.w);
            let w_p = dot(&self.w, &self.p);
            if (w_p / nf).abs() < VSMALL {
                perf.singular = true;
                break;
            }
            let alpha = w_r / w_p;
            for (x, p) in x.iter_mut().zip(&self.p) {
                *x += alpha * p;
            }
            for (r, w) in self.r.iter_mut().zip(&self.w) {
                *r -= alpha * w;
            }
            perf.final_residual = sum_mag(&self.r) / nf;
            perf.iterations += 1;
            if perf.iterations >= controls.max_iterations || perf.check_convergence(controls) {
                break;
            }
        }
        perf
    }
}

/// Preconditioned stabilised bi-conjugate gradients (OpenFOAM `PBiCGStab`) for general
/// (asymmetric) matrices.
#[derive(Debug, Clone)]
pub struct PBiCgStab {
    precon: Precon,
    r: Vec<f64>,
    r0: Vec<f64>,
    p: Vec<f64>,
    y: Vec<f64>,
    ay: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    t: Vec<f64>,
}

impl PBiCgStab {
    /// Workspace for matrices with addressing `addr`.
    pub fn new(addr: &LduAddressing, preconditioner: Preconditioner) -> Self {
        let v = vec![0.0; addr.n_cells()];
        PBiCgStab {
            precon: Precon::new(addr, preconditioner),
            r: v.clone(),
            r0: v.clone(),
            p: v.clone(),
            y: v.clone(),
            ay: v.clone(),
            s: v.clone(),
            z: v.clone(),
            t: v,
        }
    }

    /// Solve A x = b starting from `x`.
    pub fn solve(
        &mut self,
        m: &LduMatrix,
        x: &mut [f64],
        b: &[f64],
        controls: &SolverControls,
    ) -> SolverPerformance {
        let n = x.len();
        assert!(b.len() == n && m.diag.len() == n && self.r.len() == n);
        let mut perf = SolverPerformance::default();
        m.amul(x, &mut self.y);
        for c in 0..n {
            self.r[c] = b[c] - self.y[c];
        }
        let nf = norm_factor(m, x, b, &self.y, &mut self.p);
        perf.norm_factor = nf;
        perf.initial_residual = sum_mag(&self.r) / nf;
        perf.final_residual = perf.initial_residual;
        if perf.check_convergence(controls) {
            return perf;
        }
        self.precon.setup(m);
        self.r0.copy_from_slice(&self.r);
        let (mut r0r, mut alpha, mut omega) = (0.0f64, 0.0f64, 0.0f64);
        loop {
            let r0r_old = r0r;
            r0r = dot(&self.r0, &self.r);
            if r0r.abs() < VSMALL {
                perf.singular = true;
                break;
            }
            if perf.iterations == 0 {
                self.p.copy_from_slice(&self.r);
            } else {
                if omega.abs() < VSMALL {
                    perf.singular = true;
                    break;
                }
                let beta = (r0r / r0r_old) * (alpha / omega);
                for c in 0..n {
                    self.p[c] = self.r[c] + beta * (self.p[c] - omega * self.ay[c]);
                }
            }
            self.precon.apply(m, &self.p, &mut self.y);
            m.amul(&self.y, &mut self.ay);
            let r0ay = dot(&self.r0, &self.ay);
            alpha = r0r / r0ay;
            for c in 0..n {
                self.s[c] = self.r[c] - alpha * self.ay[c];
            }
            perf.final_residual = sum_mag(&self.s) / nf;
            if perf.check_convergence(controls) {
                for c in 0..n {
                    x[c] += alpha * self.y[c];
                }
                perf.iterations += 1;
                return perf;
            }
            self.precon.apply(m, &self.s, &mut self.z);
            m.amul(&self.z, &mut self.t);
            let tt = dot(&self.t, &self.t);
            if tt < VSMALL {
                for c in 0..n {
                    x[c] += alpha * self.y[c];
                }
                perf.iterations += 1;
                perf.singular = true;
                break;
            }
            omega = dot(&self.t, &self.s) / tt;
            for c in 0..n {
                x[c] += alpha * self.y[c] + omega * self.z[c];
                self.r[c] = self.s[c] - omega * self.t[c];
            }
            perf.final_residual = sum_mag(&self.r) / nf;
            perf.iterations += 1;
            if perf.iterations >= controls.max_iterations || perf.check_convergence(controls) {
                break;
            }
        }
        perf
    }
}
