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

/// Face-to-cell addressing of an LDU matrix, with the cell-to-face lists of OpenFOAM's
/// `lduAddressing` (`ownerStartAddr`, `losortAddr`, `losortStartAddr`) that let a cell
/// gather its neighbours' terms instead of the faces scattering them.
#[derive(Debug, Clone, PartialEq)]
pub struct LduAddressing {
    n_cells: usize,
    l: Vec<usize>,
    u: Vec<usize>,
    /// Faces with `l[f] == c` are `owner_start[c]..owner_start[c + 1]` (face order is by `l`).
    owner_start: Vec<usize>,
    /// Faces sorted by `u`, ascending `l` among equal `u`.
    losort: Vec<usize>,
    /// `l[losort[k]]`, the lower neighbour of each entry.
    losort_l: Vec<usize>,
    /// Entries with `u == c` are `losort_start[c]..losort_start[c + 1]`.
    losort_start: Vec<usize>,
    /// The structured form, when every face joins cells one of at most three index offsets
    /// apart (the box meshes of `cfd::mesh`).
    stencil: Option<Stencil>,
}

/// Faces of an addressing that join cells `c` and `c + offsets[k]`, `k` < 3.
#[derive(Debug, Clone, PartialEq)]
struct Stencil {
    /// Ascending; unused slots hold `n_cells` (no cell has such a neighbour).
    offsets: [usize; 3],
    /// `face[k][c]`: the face between `c` and `c + offsets[k]`, or `usize::MAX`.
    face: [Vec<usize>; 3],
}

impl Stencil {
    fn new(n_cells: usize, l: &[usize], u: &[usize]) -> Option<Stencil> {
        let mut offsets: Vec<usize> = l.iter().zip(u).map(|(l, u)| u - l).collect();
        offsets.sort_unstable();
        offsets.dedup();
        if offsets.len() > 3 || n_cells == 0 {
            return None;
        }
        offsets.resize(3, n_cells);
        let offsets = [offsets[0], offsets[1], offsets[2]];
        let mut face = [
            vec![usize::MAX; n_cells],
            vec![usize::MAX; n_cells],
            vec![usize::MAX; n_cells],
        ];
        for f in 0..l.len() {
            let k = offsets.iter().position(|&o| o == u[f] - l[f])?;
            face[k][l[f]] = f;
        }
        Some(Stencil { offsets, face })
    }
}

/// A matrix in the structured form of its addressing's [`Stencil`]: `up[k][c]` the
/// coefficient of `x[c + o_k]` in row `c`, `lo[k][c]` that of `x[c − o_k]` (zero where no
/// face). Scratch of the solvers, filled once per solve.
#[derive(Debug, Clone, Default)]
struct StencilMatrix {
    offsets: [usize; 3],
    up: [Vec<f64>; 3],
    lo: [Vec<f64>; 3],
}

impl StencilMatrix {
    fn new(addr: &LduAddressing) -> Option<Self> {
        let st = addr.stencil.as_ref()?;
        let n = addr.n_cells;
        let z = || vec![0.0; n];
        Some(StencilMatrix {
            offsets: st.offsets,
            up: [z(), z(), z()],
            lo: [z(), z(), z()],
        })
    }

    fn load(&mut self, m: &LduMatrix) {
        let st = m.addr.stencil.as_ref().expect("a stencil addressing");
        for k in 0..3 {
            let o = self.offsets[k];
            for (c, &f) in st.face[k].iter().enumerate() {
                let (up, lo) = if f == usize::MAX {
                    (0.0, 0.0)
                } else {
                    (m.upper[f], m.lower[f])
                };
                self.up[k][c] = up;
                if c + o < self.lo[k].len() {
                    self.lo[k][c + o] = lo;
                }
            }
        }
    }

    /// y = A x, the same sums as [`LduMatrix::amul`] (a missing face adds 0·x): per block
    /// of rows, one vectorisable pass per term, in the order that loop adds them.
    fn amul(&self, diag: &[f64], x: &[f64], y: &mut [f64]) {
        let n = x.len();
        let (o, up, lo) = (&self.offsets, &self.up, &self.lo);
        for_blocks(y, |c0, ys| {
            let c1 = c0 + ys.len();
            for (y, (d, x)) in ys.iter_mut().zip(diag[c0..c1].iter().zip(&x[c0..c1])) {
                *y = d * x;
            }
            for k in (0..3).rev() {
                // Rows c ≥ o_k: += lo[k][c]·x[c − o_k].
                let a = c0.max(o[k]).min(c1);
                for ((y, l), x) in ys[a - c0..]
                    .iter_mut()
                    .zip(&lo[k][a..c1])
                    .zip(&x[a - o[k].min(a)..])
                {
                    *y += l * x;
                }
            }
            for k in 0..3 {
                // Rows c < n − o_k: += up[k][c]·x[c + o_k].
                let b = c1.min(n.saturating_sub(o[k])).max(c0);
                for ((y, u), x) in ys[..b - c0]
                    .iter_mut()
                    .zip(&up[k][c0..b])
                    .zip(&x[(c0 + o[k]).min(n)..])
                {
                    *y += u * x;
                }
            }
        });
    }

    /// Offsets in use (the others are `n`).
    fn used(&self, n: usize) -> usize {
        self.offsets.iter().filter(|&&o| o < n).count()
    }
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
        let starts = |key: &[usize], order: &[usize]| {
            let mut start = vec![0; n_cells + 1];
            for &f in order {
                start[key[f] + 1] += 1;
            }
            for c in 0..n_cells {
                start[c + 1] += start[c];
            }
            start
        };
        let faces: Vec<usize> = (0..l.len()).collect();
        let owner_start = starts(&l, &faces);
        // A stable sort by u keeps face order (ascending l) among equal u.
        let mut losort = faces;
        losort.sort_by_key(|&f| u[f]);
        let losort_start = starts(&u, &losort);
        let losort_l = losort.iter().map(|&f| l[f]).collect();
        let stencil = Stencil::new(n_cells, &l, &u);
        LduAddressing {
            stencil,
            n_cells,
            l,
            u,
            owner_start,
            losort,
            losort_l,
            losort_start,
        }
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
    /// y = A x. Each row gathers its terms in the order the face loop
    /// `y[u] += lower·x[l]; y[l] += upper·x[u]` (faces ascending) adds them — the lower
    /// neighbours by ascending l, then the upper ones by ascending u — so the sums are the
    /// same bits as that loop, and rows are independent (computed in parallel, in blocks,
    /// inside a rayon pool of more than one thread).
    pub fn amul(&self, x: &[f64], y: &mut [f64]) {
        let row = |c: usize| {
            let a = self.addr;
            let mut s = self.diag[c] * x[c];
            for k in a.losort_start[c]..a.losort_start[c + 1] {
                s += self.lower[a.losort[k]] * x[a.losort_l[k]];
            }
            for f in a.owner_start[c]..a.owner_start[c + 1] {
                s += self.upper[f] * x[a.u[f]];
            }
            s
        };
        for_blocks(y, |c0, ys| {
            for (i, y) in ys.iter_mut().enumerate() {
                *y = row(c0 + i);
            }
        });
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
    /// `fwd` in `losort` order.
    fwd_losort: Vec<f64>,
    /// The sweep coefficients in stencil form (when the addressing has one):
    /// `sfwd[k][c]` = rD[c]·lo[k][c], `sbwd[k][c]` = rD[c]·up[k][c].
    sfwd: [Vec<f64>; 3],
    sbwd: [Vec<f64>; 3],
}

impl Precon {
    fn new(addr: &LduAddressing, kind: Preconditioner) -> Self {
        let nf = if kind == Preconditioner::Incomplete {
            addr.n_faces()
        } else {
            0
        };
        let stencil_arrays = || {
            let n = if kind == Preconditioner::Incomplete && addr.stencil.is_some() {
                addr.n_cells
            } else {
                0
            };
            [vec![0.0; n], vec![0.0; n], vec![0.0; n]]
        };
        Precon {
            kind,
            r_d: vec![0.0; addr.n_cells()],
            fwd: vec![0.0; nf],
            bwd: vec![0.0; nf],
            fwd_losort: vec![0.0; nf],
            // Sized here, not in `setup`: a solve does not allocate.
            sfwd: stencil_arrays(),
            sbwd: stencil_arrays(),
        }
    }

    /// Factorise. DIC/DILU: rD[u] −= upper·lower/rD[l] in face order, then invert
    /// (OpenFOAM `DICPreconditioner` / `DILUPreconditioner::calcReciprocalD`).
    fn setup(&mut self, m: &LduMatrix, op: Option<&StencilMatrix>) {
        match self.kind {
            Preconditioner::None => {}
            Preconditioner::Jacobi => {
                for (r, d) in self.r_d.iter_mut().zip(m.diag) {
                    *r = 1.0 / d;
                }
            }
            Preconditioner::Incomplete if op.is_some() => {
                let op = op.expect("checked");
                let (n, o) = (m.diag.len(), &op.offsets);
                for c in 0..n {
                    // rD[u] −= upper·lower/rD[l] over the faces into c, ascending l.
                    let mut r = m.diag[c];
                    for k in (0..3).rev() {
                        if c >= o[k] {
                            r -= op.up[k][c - o[k]] * op.lo[k][c] / self.r_d[c - o[k]];
                        }
                    }
                    self.r_d[c] = r;
                }
                for r in self.r_d.iter_mut() {
                    *r = 1.0 / *r;
                }
                for k in 0..3 {
                    for c in 0..n {
                        self.sfwd[k][c] = self.r_d[c] * op.lo[k][c];
                        self.sbwd[k][c] = self.r_d[c] * op.up[k][c];
                    }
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
                for (k, &f) in m.addr.losort.iter().enumerate() {
                    self.fwd_losort[k] = self.fwd[f];
                }
            }
        }
    }

    /// The DIC/DILU sweeps of [`Precon::apply`] in stencil form: the face loops' terms in
    /// the same order. Cells are taken in chunks of the second offset's length (a row of a
    /// box): within a chunk only the first offset's term is a recurrence, the others read
    /// cells of earlier (forward) or later (backward) chunks, final already, and are
    /// applied in passes first (the larger offset first, as the face loops do).
    ///
    /// On a 3D box inside a rayon pool of more than one thread, two threads share each
    /// sweep as a pipeline: one takes the lower half of the rows of every plane, the other
    /// the upper half, one plane behind (forward; backward the other way round), so every
    /// cell sees the values it would see serially — the same bits on any thread count.
    fn sweeps(&self, o: &[usize; 3], used: usize, r: &[f64], w: &mut [f64]) {
        let n = w.len();
        let chunk = if used >= 2 { o[1] } else { n.max(1) };
        let cells = Cells(w.as_mut_ptr());
        let box3 = used == 3 && o[0] == 1 && o[2] % o[1] == 0 && n % o[2] == 0;
        let (ny, nz) = if box3 {
            (o[2] / o[1], n / o[2])
        } else {
            (0, 0)
        };
        let parallel = rayon::current_thread_index().is_some() && rayon::current_num_threads() > 1;
        // SAFETY (all calls below): `cells` points to `w`, of `n` cells; every chunk is
        // [a, b) ⊂ [0, n) and written by one thread only; a chunk reads only cells of
        // chunks finished before it (serially, or in the pipeline after the other thread's
        // Release store of that plane, which the Acquire load below orders before the read).
        if box3 && parallel && ny >= 2 && nz >= 2 && o[2] >= 2 * BLOCK / 8 {
            use std::sync::atomic::{AtomicUsize, Ordering};
            let jh = ny / 2;
            let row = |k: usize, j: usize| k * o[2] + j * o[1];
            let done = AtomicUsize::new(0);
            rayon::join(
                || {
                    for k in 0..nz {
                        for j in 0..jh {
                            let a = row(k, j);
                            unsafe { self.forward_chunk(o, used, r, cells, a, a + o[1]) };
                        }
                        done.store(k + 1, Ordering::Release);
                    }
                },
                || {
                    for k in 0..nz {
                        wait_until(|| done.load(Ordering::Acquire) > k);
                        for j in jh..ny {
                            let a = row(k, j);
                            unsafe { self.forward_chunk(o, used, r, cells, a, a + o[1]) };
                        }
                    }
                },
            );
            let done = AtomicUsize::new(0);
            rayon::join(
                || {
                    for k in (0..nz).rev() {
                        for j in (jh..ny).rev() {
                            let a = row(k, j);
                            unsafe { self.backward_chunk(o, used, n, cells, a, a + o[1]) };
                        }
                        done.store(nz - k, Ordering::Release);
                    }
                },
                || {
                    for k in (0..nz).rev() {
                        wait_until(|| done.load(Ordering::Acquire) >= nz - k);
                        for j in (0..jh).rev() {
                            let a = row(k, j);
                            unsafe { self.backward_chunk(o, used, n, cells, a, a + o[1]) };
                        }
                    }
                },
            );
            return;
        }
        let starts = (0..n).step_by(chunk);
        for a in starts.clone() {
            unsafe { self.forward_chunk(o, used, r, cells, a, (a + chunk).min(n)) };
        }
        for a in starts.rev() {
            unsafe { self.backward_chunk(o, used, n, cells, a, (a + chunk).min(n)) };
        }
    }

    /// Forward sweep over the chunk [a, b): w = rD·r − Σ_k fwd_k·w[c − o_k], k descending.
    ///
    /// # Safety
    /// `w` points to `r.len()` cells; [a, b) is in range, written by no other thread, and
    /// every cell below `a` that it reads is final.
    unsafe fn forward_chunk(
        &self,
        o: &[usize; 3],
        used: usize,
        r: &[f64],
        w: Cells,
        a: usize,
        b: usize,
    ) {
        let w = w.0;
        let now = std::slice::from_raw_parts_mut(w.add(a), b - a);
        for ((w, rd), r) in now.iter_mut().zip(&self.r_d[a..b]).zip(&r[a..b]) {
            *w = rd * r;
        }
        for k in (1..used).rev() {
            // Cells [s, b) read [s − o_k, b − o_k), below `a` (o_k ≥ the chunk length):
            // disjoint slices, so the pass vectorises.
            let s = a.max(o[k]).min(b);
            if s == b {
                continue;
            }
            let now = std::slice::from_raw_parts_mut(w.add(s), b - s);
            let done = std::slice::from_raw_parts(w.add(s - o[k]), b - s);
            for ((w, f), v) in now.iter_mut().zip(&self.sfwd[k][s..b]).zip(done) {
                *w -= f * v;
            }
        }
        if used == 0 {
            return;
        }
        let f = &self.sfwd[0];
        let s = a.max(o[0]);
        if o[0] == 1 && s < b {
            // The recurrence with the previous cell's value kept in a register.
            let mut prev = *w.add(s - 1);
            for c in s..b {
                let v = *w.add(c) - f[c] * prev;
                *w.add(c) = v;
                prev = v;
            }
        } else {
            for c in s..b {
                *w.add(c) -= f[c] * *w.add(c - o[0]);
            }
        }
    }

    /// Backward sweep over the chunk [a, b): w −= Σ_k bwd_k·w[c + o_k], k descending,
    /// cells descending.
    ///
    /// # Safety
    /// As [`Precon::forward_chunk`], with the cells above `b` final; `n` cells.
    unsafe fn backward_chunk(
        &self,
        o: &[usize; 3],
        used: usize,
        n: usize,
        w: Cells,
        a: usize,
        b: usize,
    ) {
        let w = w.0;
        for k in (1..used).rev() {
            // Cells [a, e) read [a + o_k, e + o_k), at or above `b`: disjoint slices.
            let e = b.min(n.saturating_sub(o[k])).max(a);
            if e == a {
                continue;
            }
            let now = std::slice::from_raw_parts_mut(w.add(a), e - a);
            let later = std::slice::from_raw_parts(w.add(a + o[k]).cast_const(), e - a);
            for ((w, f), v) in now.iter_mut().zip(&self.sbwd[k][a..e]).zip(later) {
                *w -= f * v;
            }
        }
        if used == 0 {
            return;
        }
        let f = &self.sbwd[0];
        let e = b.min(n.saturating_sub(o[0])).max(a);
        if o[0] == 1 && a < e {
            let mut next = *w.add(e);
            for c in (a..e).rev() {
                let v = *w.add(c) - f[c] * next;
                *w.add(c) = v;
                next = v;
            }
        } else {
            for c in (a..e).rev() {
                *w.add(c) -= f[c] * *w.add(c + o[0]);
            }
        }
    }

    /// w = M⁻¹ r: w = rD·r, then the forward sweep w[u] −= rD[u]·lower·w[l] and the
    /// backward sweep w[l] −= rD[l]·upper·w[u].
    fn apply(&self, m: &LduMatrix, op: Option<&StencilMatrix>, r: &[f64], w: &mut [f64]) {
        match self.kind {
            Preconditioner::None => w.copy_from_slice(r),
            Preconditioner::Jacobi => {
                for ((w, rd), r) in w.iter_mut().zip(&self.r_d).zip(r) {
                    *w = rd * r;
                }
            }
            Preconditioner::Incomplete if op.is_some() => {
                let op = op.expect("checked");
                self.sweeps(&op.offsets, op.used(w.len()), r, w);
            }
            Preconditioner::Incomplete => {
                // Each cell gathers the sweep's terms in the order the face loops
                // (forward: faces ascending, w[u] −= fwd·w[l]; backward: descending,
                // w[l] −= bwd·w[u]) subtract them, so the same bits; a cell's neighbours
                // are final when it is reached.
                let a = m.addr;
                for c in 0..w.len() {
                    let mut s = self.r_d[c] * r[c];
                    for k in a.losort_start[c]..a.losort_start[c + 1] {
                        s -= self.fwd_losort[k] * w[a.losort_l[k]];
                    }
                    w[c] = s;
                }
                for c in (0..w.len()).rev() {
                    let mut s = w[c];
                    for f in (a.owner_start[c]..a.owner_start[c + 1]).rev() {
                        s -= self.bwd[f] * w[a.u[f]];
                    }
                    w[c] = s;
                }
            }
        }
    }
}

/// The cells of a vector shared by the two threads of a pipelined sweep.
#[derive(Clone, Copy)]
struct Cells(*mut f64);
// SAFETY: the sweeps write disjoint chunks and synchronise their reads (Precon::sweeps).
unsafe impl Send for Cells {}
unsafe impl Sync for Cells {}

/// Spin until `ready`, yielding the core after a while: on a machine with more runnable
/// threads than cores the thread being waited for may need this one's core.
fn wait_until(ready: impl Fn() -> bool) {
    let mut spins = 0u32;
    while !ready() {
        if spins < 2000 {
            std::hint::spin_loop();
            spins += 1;
        } else {
            std::thread::yield_now();
        }
    }
}

/// Cells per block of the parallel loops.
const BLOCK: usize = 8192;

/// `f(first cell, block)` on consecutive blocks of `y`: in parallel inside a rayon pool of
/// more than one thread, else in order. Each block is written by one call only.
fn for_blocks(y: &mut [f64], f: impl Fn(usize, &mut [f64]) + Sync) {
    use rayon::prelude::*;
    if rayon::current_thread_index().is_some() && rayon::current_num_threads() > 1 {
        y.par_chunks_mut(BLOCK)
            .enumerate()
            .for_each(|(b, ys)| f(b * BLOCK, ys));
    } else {
        for (b, ys) in y.chunks_mut(BLOCK).enumerate() {
            f(b * BLOCK, ys);
        }
    }
}

/// y = A x, in stencil form when the solver has one.
fn amul(op: Option<&StencilMatrix>, m: &LduMatrix, x: &[f64], y: &mut [f64]) {
    match op {
        Some(op) => op.amul(m.diag, x, y),
        None => m.amul(x, y),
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
    op: Option<StencilMatrix>,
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
            op: StencilMatrix::new(addr),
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
        if let Some(op) = self.op.as_mut() {
            op.load(m);
        }
        let op = self.op.as_ref();
        amul(op, m, x, &mut self.w);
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
        self.precon.setup(m, op);
        let mut w_r = 0.0;
        loop {
            let w_r_old = w_r;
            self.precon.apply(m, op, &self.r, &mut self.w);
            w_r = dot(&self.w, &self.r);
            if perf.iterations == 0 {
                self.p.copy_from_slice(&self.w);
            } else {
                let beta = w_r / w_r_old;
                for (p, w) in self.p.iter_mut().zip(&self.w) {
                    *p = w + beta * *p;
                }
            }
            amul(op, m, &self.p, &mut self.w);
            let w_p = dot(&self.w, &self.p);
            if (w_p / nf).abs() < VSMALL {
                perf.singular = true;
                break;
            }
            let alpha = w_r / w_p;
            // x += αp, r −= αw and Σ|r| in one pass (the sum in cell order, as sum_mag).
            let mut r_mag = 0.0;
            for (((x, p), r), w) in x.iter_mut().zip(&self.p).zip(&mut self.r).zip(&self.w) {
                *x += alpha * p;
                *r -= alpha * w;
                r_mag += r.abs();
            }
            perf.final_residual = r_mag / nf;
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
    op: Option<StencilMatrix>,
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
            op: StencilMatrix::new(addr),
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
        if let Some(op) = self.op.as_mut() {
            op.load(m);
        }
        let op = self.op.as_ref();
        amul(op, m, x, &mut self.y);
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
        self.precon.setup(m, op);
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
            self.precon.apply(m, op, &self.p, &mut self.y);
            amul(op, m, &self.y, &mut self.ay);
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
            self.precon.apply(m, op, &self.s, &mut self.z);
            amul(op, m, &self.z, &mut self.t);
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
