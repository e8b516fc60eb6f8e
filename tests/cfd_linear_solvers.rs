//! The LDU Krylov solvers against a dense LU solve (nalgebra) on small matrices with the
//! sparsity of a structured mesh.

use nalgebra::{DMatrix, DVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use yadefoam::cfd::linear_solver::{
    LduAddressing, LduMatrix, PBiCgStab, Pcg, Preconditioner, SolverControls,
};
use yadefoam::cfd::StructuredMesh;

const PRECONDITIONERS: [Preconditioner; 3] = [
    Preconditioner::Incomplete,
    Preconditioner::Jacobi,
    Preconditioner::None,
];

fn addressing(cells: [usize; 3]) -> LduAddressing {
    let m = StructuredMesh::new(Vector3::zeros(), cells, Vector3::new(1.0, 1.0, 1.0));
    LduAddressing::new(m.n_cells(), m.owners().to_vec(), m.neighbours().to_vec())
}

/// Diagonally dominant coefficients: off-diagonals in [−1, −0.1] (symmetric if `sym`,
/// otherwise an extra convection-like skew), diagonal = Σ|off| + [0.05, 1].
fn coefficients(
    addr: &LduAddressing,
    sym: bool,
    rng: &mut ChaCha8Rng,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let nf = addr.n_faces();
    let upper: Vec<f64> = (0..nf).map(|_| -rng.gen_range(0.1..1.0)).collect();
    let lower: Vec<f64> = if sym {
        upper.clone()
    } else {
        upper.iter().map(|u| u - rng.gen_range(0.0..2.0)).collect()
    };
    let mut diag: Vec<f64> = (0..addr.n_cells())
        .map(|_| rng.gen_range(0.05..1.0))
        .collect();
    for f in 0..nf {
        diag[addr.lower_addr()[f]] += upper[f].abs().max(lower[f].abs());
        diag[addr.upper_addr()[f]] += upper[f].abs().max(lower[f].abs());
    }
    (diag, upper, lower)
}

fn controls(tolerance: f64, preconditioner: Preconditioner) -> SolverControls {
    SolverControls {
        tolerance,
        rel_tol: 0.0,
        max_iterations: 1000,
        preconditioner,
    }
}

/// Σ|b − Ax| / normFactor recomputed from its definition (OpenFOAM lduMatrix::solver).
fn normalised_residual(m: &LduMatrix, x: &[f64], b: &[f64], norm_factor: f64) -> f64 {
    let mut ax = vec![0.0; x.len()];
    m.amul(x, &mut ax);
    ax.iter().zip(b).map(|(a, b)| (b - a).abs()).sum::<f64>() / norm_factor
}

fn dense_solution(m: &LduMatrix, b: &[f64]) -> DVector<f64> {
    let a: DMatrix<f64> = m.to_dense();
    a.lu()
        .solve(&DVector::from_column_slice(b))
        .expect("non-singular")
}

fn rel_error(x: &[f64], exact: &DVector<f64>) -> f64 {
    let d: f64 = x
        .iter()
        .zip(exact.iter())
        .map(|(a, b)| (a - b).powi(2))
        .sum();
    (d / exact.norm_squared()).sqrt()
}

#[test]
fn amul_matches_dense_product() {
    let addr = addressing([3, 2, 2]);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (diag, upper, lower) = coefficients(&addr, false, &mut rng);
    let m = LduMatrix {
        addr: &addr,
        diag: &diag,
        upper: &upper,
        lower: &lower,
    };
    let x: Vec<f64> = (0..addr.n_cells())
        .map(|_| rng.gen_range(-1.0..1.0))
        .collect();
    let mut y = vec![0.0; x.len()];
    m.amul(&x, &mut y);
    let yd = m.to_dense() * DVector::from_column_slice(&x);
    for (a, b) in y.iter().zip(yd.iter()) {
        assert!((a - b).abs() < 1e-14);
    }
}

#[test]
fn pcg_matches_dense_solve() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for cells in [[5, 1, 1], [4, 3, 1], [3, 3, 3]] {
        let addr = addressing(cells);
        let n = addr.n_cells();
        let (diag, upper, _) = coefficients(&addr, true, &mut rng);
        let m = LduMatrix {
            addr: &addr,
            diag: &diag,
            upper: &upper,
            lower: &upper,
        };
        let b: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let exact = dense_solution(&m, &b);
        for pc in PRECONDITIONERS {
            let mut solver = Pcg::new(&addr, pc);
            let mut x = vec![0.0; n];
            let c = controls(1e-13, pc);
            let perf = solver.solve(&m, &mut x, &b, &c);
            // Diagonally dominant with margin >= 0.05 relative to entries of O(1):
            // condition number below ~100, so a normalised residual of 1e-13 bounds the
            // relative error well below 1e-9.
            assert!(perf.converged && !perf.singular, "{pc:?} {perf:?}");
            assert!(
                rel_error(&x, &exact) < 1e-9,
                "{pc:?}: {}",
                rel_error(&x, &exact)
            );
            // The reported residual is OpenFOAM's normalised residual of the returned x, up
            // to the round-off of the recursively updated residual vector: a few n·ε
            // (n <= 27 unknowns, ε = 2.2e-16) on a normalised scale of O(1), so 1e-14.
            let r = normalised_residual(&m, &x, &b, perf.norm_factor);
            assert!((r - perf.final_residual).abs() < 1e-14, "{r} vs {perf:?}");
            assert!(perf.final_residual < 1e-13);
        }
    }
}

#[test]
fn pbicgstab_matches_dense_solve() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for cells in [[6, 1, 1], [4, 3, 1], [3, 3, 3]] {
        let addr = addressing(cells);
        let n = addr.n_cells();
        let (diag, upper, lower) = coefficients(&addr, false, &mut rng);
        let m = LduMatrix {
            addr: &addr,
            diag: &diag,
            upper: &upper,
            lower: &lower,
        };
        let b: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let exact = dense_solution(&m, &b);
        for pc in PRECONDITIONERS {
            let mut solver = PBiCgStab::new(&addr, pc);
            let mut x: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let perf = solver.solve(&m, &mut x, &b, &controls(1e-13, pc));
            // Same bound as for PCG: strictly diagonally dominant rows.
            assert!(perf.converged, "{pc:?} {perf:?}");
            assert!(
                rel_error(&x, &exact) < 1e-9,
                "{pc:?}: {}",
                rel_error(&x, &exact)
            );
            let r = normalised_residual(&m, &x, &b, perf.norm_factor);
            assert!((r - perf.final_residual).abs() < 1e-14, "{r} vs {perf:?}");
        }
    }
}

#[test]
fn incomplete_factorisation_is_exact_on_a_chain() {
    // On a 1D chain (tridiagonal matrix) DIC/DILU produce no fill-in, so the
    // preconditioner is the exact inverse: one iteration must reach round-off.
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let addr = addressing([12, 1, 1]);
    let n = addr.n_cells();
    let b: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let c = controls(1e-12, Preconditioner::Incomplete);
    for sym in [true, false] {
        let (diag, upper, lower) = coefficients(&addr, sym, &mut rng);
        let m = LduMatrix {
            addr: &addr,
            diag: &diag,
            upper: &upper,
            lower: &lower,
        };
        let mut x = vec![0.0; n];
        let perf = if sym {
            Pcg::new(&addr, Preconditioner::Incomplete).solve(&m, &mut x, &b, &c)
        } else {
            PBiCgStab::new(&addr, Preconditioner::Incomplete).solve(&m, &mut x, &b, &c)
        };
        assert_eq!(perf.iterations, 1, "symmetric {sym}: {perf:?}");
        // Exact factorisation: error at round-off level (1e-12 for n = 12, cond < 100).
        assert!(rel_error(&x, &dense_solution(&m, &b)) < 1e-12);
    }
}

#[test]
fn stopping_rules_follow_openfoam() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let addr = addressing([5, 4, 3]);
    let n = addr.n_cells();
    let (diag, upper, _) = coefficients(&addr, true, &mut rng);
    let m = LduMatrix {
        addr: &addr,
        diag: &diag,
        upper: &upper,
        lower: &upper,
    };
    let b: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let exact = dense_solution(&m, &b);
    // Already converged initial guess: no iteration.
    let mut x: Vec<f64> = exact.iter().copied().collect();
    let perf = Pcg::new(&addr, Preconditioner::Incomplete).solve(
        &m,
        &mut x,
        &b,
        &controls(1e-8, Preconditioner::Incomplete),
    );
    assert_eq!(perf.iterations, 0);
    assert!(perf.converged && perf.initial_residual < 1e-8);
    // Relative tolerance: stop as soon as the residual fell by the factor rel_tol.
    for pc in PRECONDITIONERS {
        let c = SolverControls {
            tolerance: 0.0,
            rel_tol: 0.1,
            max_iterations: 1000,
            preconditioner: pc,
        };
        let mut x = vec![0.0; n];
        let perf = Pcg::new(&addr, pc).solve(&m, &mut x, &b, &c);
        assert!(perf.converged && perf.final_residual < 0.1 * perf.initial_residual);
        let mut x = vec![0.0; n];
        let perf2 = Pcg::new(&addr, pc).solve(
            &m,
            &mut x,
            &b,
            &SolverControls {
                max_iterations: perf.iterations - 1,
                ..c
            },
        );
        assert!(!perf2.converged || perf.iterations == 1);
    }
    // Iteration cap.
    let mut x = vec![0.0; n];
    let c = SolverControls {
        tolerance: 1e-30,
        rel_tol: 0.0,
        max_iterations: 3,
        preconditioner: Preconditioner::None,
    };
    let perf = Pcg::new(&addr, Preconditioner::None).solve(&m, &mut x, &b, &c);
    assert_eq!(perf.iterations, 3);
    assert!(!perf.converged);
}

/// PCG on a symmetric matrix, PBiCGStab on another, from x.
fn solve(
    sym: bool,
    m: &LduMatrix,
    pc: Preconditioner,
    x: &mut [f64],
    b: &[f64],
    c: &SolverControls,
) -> yadefoam::cfd::SolverPerformance {
    if sym {
        Pcg::new(m.addr, pc).solve(m, x, b, c)
    } else {
        PBiCgStab::new(m.addr, pc).solve(m, x, b, c)
    }
}

/// The box addressing with some faces left out (baffles) and, if `general`, faces of zero
/// coefficient from cell 0 to cells 2, 3 and 4: four index offsets or more (the box has at
/// most three, none of them 2, 3 or 4 here), so the solvers take the face-list path
/// instead of the structured (stencil) one. `real` marks the box's own faces.
fn box_with_baffles(cells: [usize; 3], general: bool) -> (LduAddressing, Vec<bool>) {
    let a = addressing(cells);
    let (mut l, mut u, mut real) = (Vec::new(), Vec::new(), Vec::new());
    for f in 0..a.n_faces() {
        let (lf, uf) = (a.lower_addr()[f], a.upper_addr()[f]);
        if f % 7 == 3 {
            continue; // a baffle
        }
        l.push(lf);
        u.push(uf);
        real.push(true);
        if general && f == 0 {
            assert_eq!((lf, uf), (0, 1));
            for v in [2, 3, 4] {
                l.push(0);
                u.push(v);
                real.push(false);
            }
        }
    }
    (LduAddressing::new(a.n_cells(), l, u), real)
}

/// The structured form of the box matrices (three index offsets: solvers gather a cell's
/// terms in per-offset passes) gives the same bits as the face loops, for both solvers
/// and every preconditioner, on 3D, 2D and 1D boxes with baffles: a zero-coefficient face
/// only adds 0·x, so both ways must agree exactly, iterations included.
#[test]
fn the_structured_form_gives_the_bits_of_the_face_loops() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for cells in [[7, 5, 4], [9, 1, 6], [1, 1, 13], [33, 3, 2]] {
        let (st, _) = box_with_baffles(cells, false);
        let (ge, real) = box_with_baffles(cells, true);
        assert_eq!(ge.n_faces(), st.n_faces() + 3);
        for sym in [true, false] {
            let (diag, upper, lower) = coefficients(&st, sym, &mut rng);
            // The same coefficients on the general addressing, zero on the extra face.
            let widen = |v: &[f64]| {
                let mut it = v.iter();
                real.iter()
                    .map(|&r| if r { *it.next().unwrap() } else { 0.0 })
                    .collect::<Vec<f64>>()
            };
            let (gu, gl) = (widen(&upper), widen(&lower));
            let ms = LduMatrix {
                addr: &st,
                diag: &diag,
                upper: &upper,
                lower: &lower,
            };
            let mg = LduMatrix {
                addr: &ge,
                diag: &diag,
                upper: &gu,
                lower: &gl,
            };
            let n = diag.len();
            let b: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
            for pc in PRECONDITIONERS {
                let c = controls(1e-12, pc);
                let (mut xs, mut xg) = (vec![0.0; n], vec![0.0; n]);
                let ps = solve(sym, &ms, pc, &mut xs, &b, &c);
                let pg = solve(sym, &mg, pc, &mut xg, &b, &c);
                assert!(
                    ps.converged && ps.iterations > 0,
                    "{cells:?} {pc:?}: {ps:?}"
                );
                assert_eq!(ps.iterations, pg.iterations, "{cells:?} sym {sym} {pc:?}");
                assert_eq!(ps.final_residual, pg.final_residual);
                assert_eq!(xs, xg, "{cells:?} sym {sym} {pc:?}: not the same bits");
            }
        }
    }
}

/// Inside a rayon pool of two threads the solvers share their loops (the matrix product by
/// blocks of rows, the incomplete-factorisation sweeps as a two-thread pipeline over the
/// planes of a 3D box): the same bits as serially, iterations included, for the symmetric
/// and the asymmetric solver. The box's planes (64 × 40 cells) are above the size from
/// which the sweeps are pipelined.
#[test]
fn two_threads_give_the_bits_of_one() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for cells in [[64, 40, 6], [64, 40, 1], [50, 1, 60]] {
        let (addr, _) = box_with_baffles(cells, false);
        for sym in [true, false] {
            let (diag, upper, lower) = coefficients(&addr, sym, &mut rng);
            let m = LduMatrix {
                addr: &addr,
                diag: &diag,
                upper: &upper,
                lower: &lower,
            };
            let n = diag.len();
            let b: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let c = controls(1e-10, Preconditioner::Incomplete);
            let (mut x1, mut x2) = (vec![0.0; n], vec![0.0; n]);
            let pc = Preconditioner::Incomplete;
            let p1 = solve(sym, &m, pc, &mut x1, &b, &c);
            let p2 = pool.install(|| solve(sym, &m, pc, &mut x2, &b, &c));
            assert!(p1.converged && p1.iterations > 2, "{cells:?}: {p1:?}");
            assert_eq!(p1.iterations, p2.iterations, "{cells:?} sym {sym}");
            assert_eq!(
                x1, x2,
                "{cells:?} sym {sym}: not the same bits on two threads"
            );
        }
    }
}
