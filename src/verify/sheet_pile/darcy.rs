//! The same-mesh reference of the sheet pile: a steady Darcy–Forchheimer seepage solve on the
//! run's own mesh, independent of the coupled solver.
//!
//! The mesh is the x–z plane of the run (one cell in y, plane strain), cell-centred finite
//! volumes. Each cell has its porosity n from `head_field_0.csv` and the hydraulic
//! conductivity ("permeability" of SPEC §4.4) [m/s]
//!
//! * [`Law::Darcy`]: Kozeny–Carman k(n) = ρ g d² n³/(150 μ (1−n)²)
//!   ([`soil::permeability_kozeny_carman`]);
//! * [`Law::Ergun`]: k(n, |u*|) = ρ g d² n³/(150 μ (1−n)² + 1.75 ρ d (1−n)|u*|)
//!   ([`soil::permeability_ergun`], the Forchheimer law of the run's Ergun drag), |u*| the
//!   local superficial speed of the cell (the mean of its two opposite face fluxes per axis).
//!   Picard iteration on k(|u*|), under-relaxed by [`RELAXATION`], until the discharge
//!   changes by less than [`PICARD_TOLERANCE`] relative; an error after [`PICARD_MAX`].
//!
//! Superficial flux u* = −(k/(ρ g)) ∇p, div u* = 0. Face conductance of two cells: the
//! harmonic mean of their k (the series law, half a cell on each side); a fixed-pressure
//! boundary face is half a cell from its cell centre. The other boundaries and the baffle
//! faces carry no flow. The system is symmetric positive definite (banded, bandwidth nx) and
//! is solved by a banded Cholesky factorisation, exact up to round-off.
//!
//! [`RunModel::of_run`] builds the problem of a run folder from its `summary.json`: the mesh
//! (`parameters.mesh`), the baffles (`parameters.cfd.baffles`, x-normal), the pressures of the
//! top (`parameters.cfd.patches.zmax` and its parts, `parameters.head.part` at the level's
//! p_upstream), the outflow part (`parameters.head.outflow`) and the exit cell
//! (`parameters.observe.<name>.cell` of the `exit_gradient` observer). The discharge per metre
//! of slab thickness is the outward boundary flux through the outflow part's faces, and the
//! exit gradient is that of the run's observer (`src/observe/exit_gradient.rs`):
//! i_e = (p_b − p_s)/(ρ g Δz), p_b the pressure of the exit cell's bottom face under the
//! series law of the two cells, p_s the outflow part's pressure. Units: SI.

use anyhow::{bail, Context, Result};
use serde::de::DeserializeOwned;

use super::files::{HeadField, RunSummary};
use super::Material;
use crate::box_face::BoxFace;
use crate::cfd::config::{Axis, Baffle, MeshSection, Patch, Patches, PressureBc, VelocityBc};
use crate::cfd::faces::{BaffleBox, FaceGrid, PartBox};
use crate::verify::soil;

/// Under-relaxation of the Picard update of k(|u*|): k ← k + ω (k_Ergun − k).
pub const RELAXATION: f64 = 0.5;
/// Convergence of the Picard iteration: |Δq| ≤ tolerance · |q| between two solves.
pub const PICARD_TOLERANCE: f64 = 1e-8;
/// Largest number of Picard solves.
pub const PICARD_MAX: usize = 500;

/// The permeability law of a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Law {
    /// Linear: Kozeny–Carman (Ergun's viscous term).
    Darcy,
    /// Ergun (Forchheimer): viscous and inertial terms, k depends on |u*|.
    Ergun,
}

impl Law {
    pub fn name(self) -> &'static str {
        match self {
            Law::Darcy => "Darcy (Kozeny-Carman)",
            Law::Ergun => "Ergun (Darcy-Forchheimer)",
        }
    }
}

/// A steady seepage problem on an nx × nz cell-centred mesh (cell (i, j) = j nx + i, i along
/// x fastest, j up).
#[derive(Debug, Clone, PartialEq)]
pub struct Seepage {
    pub nx: usize,
    pub nz: usize,
    /// Cell size [m].
    pub dx: f64,
    pub dz: f64,
    /// Porosity of each cell [-], in (0, 1).
    pub porosity: Vec<f64>,
    /// Fixed excess pressure [Pa] of each top face (`None`: no flow), nx entries.
    pub top: Vec<Option<f64>>,
    /// Same for the bottom faces.
    pub bottom: Vec<Option<f64>>,
    /// Closed x-normal faces: face i (0..=nx, between cells i−1 and i) of row j at
    /// j (nx+1) + i. The side faces (i = 0, nx) are always closed.
    pub closed_x: Vec<bool>,
    pub material: Material,
}

/// The solution of a [`Seepage`] problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub law: Law,
    /// Cell pressures [Pa].
    pub p: Vec<f64>,
    /// Cell conductivities the pressures were solved with [m/s].
    pub k: Vec<f64>,
    /// Superficial speed |u*| of each cell [m/s].
    pub speed: Vec<f64>,
    /// x-face fluxes per metre of thickness [m²/s], +x, layout of [`Seepage::closed_x`].
    pub flux_x: Vec<f64>,
    /// z-face fluxes per metre of thickness [m²/s], +z: face j (0..=nz) of column i at
    /// j nx + i.
    pub flux_z: Vec<f64>,
    /// Linear solves done (1 for Darcy).
    pub iterations: usize,
}

fn harmonic(a: f64, b: f64) -> f64 {
    if a + b > 0.0 {
        2.0 * a * b / (a + b)
    } else {
        0.0
    }
}

impl Seepage {
    /// A problem with every top and bottom face closed and no baffle.
    pub fn closed(
        nx: usize,
        nz: usize,
        dx: f64,
        dz: f64,
        porosity: Vec<f64>,
        material: Material,
    ) -> Self {
        Seepage {
            nx,
            nz,
            dx,
            dz,
            porosity,
            top: vec![None; nx],
            bottom: vec![None; nx],
            closed_x: vec![false; (nx + 1) * nz],
            material,
        }
    }

    fn validate(&self) -> Result<()> {
        let n = self.nx * self.nz;
        if n == 0 || self.porosity.len() != n {
            bail!(
                "seepage solve: {} porosities for {} x {} cells",
                self.porosity.len(),
                self.nx,
                self.nz
            );
        }
        if self.top.len() != self.nx
            || self.bottom.len() != self.nx
            || self.closed_x.len() != (self.nx + 1) * self.nz
        {
            bail!(
                "seepage solve: boundary arrays do not match the {} x {} mesh",
                self.nx,
                self.nz
            );
        }
        if let Some(c) = self.porosity.iter().position(|v| !(*v > 0.0 && *v < 1.0)) {
            bail!(
                "seepage solve: porosity {} of cell {c} is not in (0, 1) (Kozeny-Carman needs a packed cell)",
                self.porosity[c]
            );
        }
        if self.top.iter().chain(&self.bottom).all(Option::is_none) {
            bail!("seepage solve: no fixed-pressure boundary face");
        }
        Ok(())
    }

    /// Kozeny–Carman conductivity of cell c [m/s].
    fn k_darcy(&self, c: usize) -> f64 {
        self.material.permeability(self.porosity[c])
    }

    /// Ergun conductivity of cell c at superficial speed `u` [m/s].
    fn k_ergun(&self, c: usize, u: f64) -> f64 {
        let m = &self.material;
        soil::permeability_ergun(u, self.porosity[c], m.d, m.mu, m.rho_w, m.g)
    }

    fn is_closed_x(&self, i: usize, j: usize) -> bool {
        i == 0 || i == self.nx || self.closed_x[j * (self.nx + 1) + i]
    }

    /// Conductances [m²/(Pa s)] per metre of thickness: flux = C Δp.
    fn c_x(&self, k: &[f64], i: usize, j: usize) -> f64 {
        if self.is_closed_x(i, j) {
            return 0.0;
        }
        let (a, b) = (j * self.nx + i - 1, j * self.nx + i);
        harmonic(k[a], k[b]) / (self.material.rho_w * self.material.g) * self.dz / self.dx
    }

    fn c_z(&self, k: &[f64], i: usize, j: usize) -> f64 {
        let rg = self.material.rho_w * self.material.g;
        let nx = self.nx;
        if j == 0 || j == self.nz {
            let fixed = if j == 0 { self.bottom[i] } else { self.top[i] };
            let c = if j == 0 { i } else { (self.nz - 1) * nx + i };
            return if fixed.is_some() {
                k[c] / rg * self.dx / (0.5 * self.dz)
            } else {
                0.0
            };
        }
        harmonic(k[(j - 1) * nx + i], k[j * nx + i]) / rg * self.dx / self.dz
    }

    /// Cell pressures for the conductivities `k`.
    fn pressures(&self, k: &[f64]) -> Result<Vec<f64>> {
        let (nx, nz) = (self.nx, self.nz);
        let n = nx * nz;
        let mut band = Band::new(n, nx);
        let mut b = vec![0.0; n];
        for j in 0..nz {
            for i in 0..nx {
                let c = j * nx + i;
                if i + 1 < nx {
                    let t = self.c_x(k, i + 1, j);
                    band.add_pair(c, c + 1, t);
                }
                if j + 1 < nz {
                    let t = self.c_z(k, i, j + 1);
                    band.add_pair(c, c + nx, t);
                }
                if j == 0 {
                    if let Some(p) = self.bottom[i] {
                        let t = self.c_z(k, i, 0);
                        band.add_diag(c, t);
                        b[c] += t * p;
                    }
                }
                if j + 1 == nz {
                    if let Some(p) = self.top[i] {
                        let t = self.c_z(k, i, nz);
                        band.add_diag(c, t);
                        b[c] += t * p;
                    }
                }
            }
        }
        band.solve(&mut b)?;
        Ok(b)
    }

    /// Face fluxes (x, z) of the pressures `p` with the conductivities `k`.
    fn fluxes(&self, k: &[f64], p: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (nx, nz) = (self.nx, self.nz);
        let mut fx = vec![0.0; (nx + 1) * nz];
        let mut fz = vec![0.0; nx * (nz + 1)];
        for j in 0..nz {
            for i in 1..nx {
                let c = j * nx + i;
                fx[j * (nx + 1) + i] = self.c_x(k, i, j) * (p[c - 1] - p[c]);
            }
        }
        for i in 0..nx {
            for j in 0..=nz {
                let f = if j == 0 {
                    self.bottom[i].map_or(0.0, |pb| self.c_z(k, i, 0) * (pb - p[i]))
                } else if j == nz {
                    let c = (nz - 1) * nx + i;
                    self.top[i].map_or(0.0, |pt| self.c_z(k, i, nz) * (p[c] - pt))
                } else {
                    self.c_z(k, i, j) * (p[(j - 1) * nx + i] - p[j * nx + i])
                };
                fz[j * nx + i] = f;
            }
        }
        (fx, fz)
    }

    /// Superficial speed of each cell: the mean of the two face fluxes along each axis.
    fn speeds(&self, fx: &[f64], fz: &[f64]) -> Vec<f64> {
        let nx = self.nx;
        (0..nx * self.nz)
            .map(|c| {
                let (i, j) = (c % nx, c / nx);
                let ux = 0.5 * (fx[j * (nx + 1) + i] + fx[j * (nx + 1) + i + 1]) / self.dz;
                let uz = 0.5 * (fz[j * nx + i] + fz[(j + 1) * nx + i]) / self.dx;
                ux.hypot(uz)
            })
            .collect()
    }

    /// Half the sum of |boundary flux| over the fixed-pressure faces [m²/s]: the discharge
    /// through the domain (what goes in comes out).
    fn throughput(&self, fz: &[f64]) -> f64 {
        let nx = self.nx;
        0.5 * (fz[..nx]
            .iter()
            .chain(&fz[self.nz * nx..])
            .map(|f| f.abs())
            .sum::<f64>())
    }

    /// The steady solution under `law`.
    pub fn solve(&self, law: Law) -> Result<Solution> {
        self.validate()?;
        let n = self.nx * self.nz;
        let mut k: Vec<f64> = (0..n).map(|c| self.k_darcy(c)).collect();
        let mut q_prev = f64::NAN;
        let mut change = f64::NAN;
        for it in 1..=PICARD_MAX {
            let p = self.pressures(&k)?;
            let (fx, fz) = self.fluxes(&k, &p);
            let speed = self.speeds(&fx, &fz);
            let q = self.throughput(&fz);
            change = (q - q_prev).abs();
            let done = law == Law::Darcy || change <= PICARD_TOLERANCE * q.abs();
            if done {
                return Ok(Solution {
                    law,
                    p,
                    k,
                    speed,
                    flux_x: fx,
                    flux_z: fz,
                    iterations: it,
                });
            }
            for (c, kc) in k.iter_mut().enumerate() {
                *kc += RELAXATION * (self.k_ergun(c, speed[c]) - *kc);
            }
            q_prev = q;
            if !q.is_finite() {
                break;
            }
        }
        bail!(
            "seepage solve ({}): the Picard iteration on k(|u*|) did not converge in {PICARD_MAX} solves (last |dq| = {change:e} m2/s)",
            law.name()
        )
    }
}

impl Solution {
    /// Outward discharge per metre of thickness through the top faces `columns` [m²/s].
    pub fn top_outflow(&self, s: &Seepage, columns: &[usize]) -> f64 {
        columns.iter().map(|&i| self.flux_z[s.nz * s.nx + i]).sum()
    }

    /// The pressure of the bottom face of cell (i, j) as the run's observer reads it
    /// ([`crate::observe::line::VerticalLine::pressure_at`]): between two cells the series
    /// law p_f = (p_a r_b + p_b r_a)/(r_a + r_b) with r = 1/k; on the bottom of the mesh the
    /// linear extrapolation of the two lowest cells.
    pub fn bottom_face_pressure(&self, s: &Seepage, i: usize, j: usize) -> f64 {
        let nx = s.nx;
        if j == 0 {
            return if s.nz > 1 {
                let (p0, p1) = (self.p[i], self.p[nx + i]);
                p0 - 0.5 * (p1 - p0)
            } else {
                self.p[i]
            };
        }
        let (a, b) = ((j - 1) * nx + i, j * nx + i);
        let (ka, kb) = (self.k[a], self.k[b]);
        (self.p[a] * ka + self.p[b] * kb) / (ka + kb)
    }
}

/// A symmetric banded matrix (upper band, half-bandwidth w) and its in-place Cholesky solve.
struct Band {
    n: usize,
    w: usize,
    /// a[r (w+1) + d] = A[r][r+d].
    a: Vec<f64>,
}

impl Band {
    fn new(n: usize, w: usize) -> Self {
        Band {
            n,
            w,
            a: vec![0.0; n * (w + 1)],
        }
    }

    fn add_diag(&mut self, r: usize, v: f64) {
        self.a[r * (self.w + 1)] += v;
    }

    /// A conductance t between rows r < s.
    fn add_pair(&mut self, r: usize, s: usize, t: f64) {
        let w1 = self.w + 1;
        self.a[r * w1] += t;
        self.a[s * w1] += t;
        self.a[r * w1 + (s - r)] -= t;
    }

    /// Solve A x = b in place (b becomes x): A = Uᵀ U.
    fn solve(&mut self, b: &mut [f64]) -> Result<()> {
        let (n, w) = (self.n, self.w);
        let w1 = w + 1;
        let u = &mut self.a;
        for r in 0..n {
            for d in 0..=w.min(n - 1 - r) {
                let c = r + d;
                let mut s = u[r * w1 + d];
                for k in c.saturating_sub(w)..r {
                    s -= u[k * w1 + (r - k)] * u[k * w1 + (c - k)];
                }
                if d == 0 {
                    if !(s > 0.0) {
                        bail!("seepage solve: the matrix is not positive definite at row {r} (a cell without a path to a fixed pressure?)");
                    }
                    u[r * w1] = s.sqrt();
                } else {
                    u[r * w1 + d] = s / u[r * w1];
                }
            }
        }
        for r in 0..n {
            let mut s = b[r];
            for k in r.saturating_sub(w)..r {
                s -= u[k * w1 + (r - k)] * b[k];
            }
            b[r] = s / u[r * w1];
        }
        for r in (0..n).rev() {
            let mut s = b[r];
            for d in 1..=w.min(n - 1 - r) {
                s -= u[r * w1 + d] * b[r + d];
            }
            b[r] = s / u[r * w1];
        }
        Ok(())
    }
}

/// The same-mesh problem of a sheet-pile run at one head level.
#[derive(Debug, Clone, PartialEq)]
pub struct RunModel {
    pub seepage: Seepage,
    /// Top-face columns of the outflow part.
    pub outflow: Vec<usize>,
    /// The exit cell (i, j).
    pub exit_cell: (usize, usize),
    /// Pressure of the outflow surface p_s [Pa] (the outflow part's fixed value, else 0,
    /// as the observer).
    pub p_surface: f64,
}

/// Discharge and exit gradient of a same-mesh solve. (The observer sums the cell-centred
/// n U_z of the top cells behind the outflow part; over a row closed at both ends, the pile
/// and the side wall, the sum of the cells' mean face fluxes equals that of their top faces,
/// so the boundary flux is the same number.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SameMesh {
    pub law: Law,
    /// Discharge through the outflow part per metre of thickness [m²/s], outward positive.
    pub discharge: f64,
    /// Exit gradient i_e [-] (the observer's definition).
    pub exit_gradient: f64,
    /// Largest cell superficial speed [m/s].
    pub max_speed: f64,
    /// Linear solves.
    pub iterations: usize,
}

fn typed<T: DeserializeOwned>(summary: &RunSummary, key: &str) -> Result<T> {
    let v = summary
        .get(key)
        .with_context(|| format!("{}: `{key}` missing", summary.path().display()))?;
    serde_json::from_value(v.clone()).with_context(|| {
        format!(
            "{}: `{key}` is not in the format of the case file",
            summary.path().display()
        )
    })
}

/// Whether a velocity condition lets no fluid through (a wall, slip or empty side).
fn no_flow(u: &VelocityBc) -> bool {
    match u {
        VelocityBc::FixedValue { value } => value.iter().all(|v| *v == 0.0),
        VelocityBc::Slip | VelocityBc::Empty => true,
        VelocityBc::SuperficialInlet { .. } | VelocityBc::ZeroGradient => false,
    }
}

impl RunModel {
    /// The problem of the run described by `summary`, with the cell porosities of `field`,
    /// the material `material` and `p_upstream` [Pa] on the `parameters.head.part` part.
    /// Refuses a run that is not a plane sheet-pile geometry.
    pub fn of_run(
        summary: &RunSummary,
        field: &HeadField,
        material: Material,
        p_upstream: f64,
    ) -> Result<Self> {
        let file = summary.path().display().to_string();
        let mesh: MeshSection = typed(summary, "parameters.mesh")?;
        if mesh.cells.len() != 3 || mesh.lengths.len() != 3 || mesh.origin.len() != 3 {
            bail!("{file}: `parameters.mesh` needs three cells, lengths and origin entries");
        }
        if mesh.cells[1] != 1 {
            bail!(
                "{file}: `parameters.mesh.cells.1` = {}: the same-mesh seepage solve is plane (x-z), one cell in y",
                mesh.cells[1]
            );
        }
        let (nx, nz) = (mesh.cells[0], mesh.cells[2]);
        if field.nx != nx || field.nz != nz {
            bail!(
                "{file}: `parameters.mesh.cells` = {nx} x 1 x {nz} but the head field has {} x {} cells",
                field.nx,
                field.nz
            );
        }
        let grid = FaceGrid::of_section(&mesh);
        let (dx, dz) = (grid.spacing[0], grid.spacing[2]);
        let mut seepage = Seepage::closed(nx, nz, dx, dz, field.porosity.clone(), material);

        let baffles: Vec<Baffle> = typed(summary, "parameters.cfd.baffles")?;
        if baffles.is_empty() {
            bail!("{file}: `parameters.cfd.baffles` is empty: no sheet pile");
        }
        let mut pile_plane = None;
        for (b, baffle) in baffles.iter().enumerate() {
            if baffle.axis != Axis::X {
                bail!(
                    "{file}: `parameters.cfd.baffles.{b}.axis` = {:?}: the same-mesh seepage solve takes x-normal baffles (a vertical pile) only",
                    baffle.axis
                );
            }
            let plane = grid.interior_plane(0, baffle.position).with_context(|| {
                format!(
                    "{file}: `parameters.cfd.baffles.{b}.position` = {} is not an interior cell-face plane",
                    baffle.position
                )
            })?;
            pile_plane.get_or_insert(plane);
            let faces = grid.baffle_faces(&BaffleBox {
                axis: 0,
                position: baffle.position,
                from: &baffle.from,
                to: &baffle.to,
            });
            for f in faces {
                // Tangential axes of x: (y, z).
                seepage.closed_x[f.t[1] * (nx + 1) + f.plane] = true;
            }
        }

        let patches: Patches = typed(summary, "parameters.cfd.patches")?;
        for (name, patch) in [
            ("xmin", &patches.xmin),
            ("xmax", &patches.xmax),
            ("ymin", &patches.ymin),
            ("ymax", &patches.ymax),
            ("zmin", &patches.zmin),
        ] {
            if let Some(p) = patch {
                let fixed_p = matches!(p.p, PressureBc::FixedValue { .. });
                if fixed_p || !no_flow(&p.u) || !p.parts.is_empty() {
                    bail!(
                        "{file}: `parameters.cfd.patches.{name}` is not a closed side (the same-mesh seepage solve has fixed pressures on zmax only)"
                    );
                }
            }
        }
        let top: &Patch = patches.zmax.as_ref().with_context(|| {
            format!("{file}: `parameters.cfd.patches.zmax` is null: no ground surface")
        })?;
        let head_part: String = typed(summary, "parameters.head.part")?;
        let outflow_part: String = typed(summary, "parameters.head.outflow")?;
        let index_of = |key: &str, name: &str| {
            top.parts.iter().position(|p| p.name == name).with_context(|| {
                format!("{file}: `{key}` = {name:?} is not a part of `parameters.cfd.patches.zmax.parts` (the same-mesh seepage solve needs it on the top)")
            })
        };
        let head_index = index_of("parameters.head.part", &head_part)?;
        let out_index = index_of("parameters.head.outflow", &outflow_part)?;
        // The faces of each part, later parts winning (the fluid engines' rule).
        let mut owner: Vec<Option<usize>> = vec![None; nx];
        for (q, part) in top.parts.iter().enumerate() {
            for f in grid.part_faces(&PartBox {
                face: BoxFace::Zmax,
                from: &part.from,
                to: &part.to,
            }) {
                owner[f.t[0]] = Some(q);
            }
        }
        for (i, o) in owner.iter().enumerate() {
            let (p, u, key) = match o {
                Some(q) if *q == head_index => (Some(p_upstream), None, String::new()),
                Some(q) => {
                    let part = &top.parts[*q];
                    (
                        match part.p.as_ref().unwrap_or(&top.p) {
                            PressureBc::FixedValue { value } => Some(*value),
                            _ => None,
                        },
                        Some(part.u.as_ref().unwrap_or(&top.u)),
                        format!("parameters.cfd.patches.zmax.parts.{q}"),
                    )
                }
                None => (
                    match top.p {
                        PressureBc::FixedValue { value } => Some(value),
                        _ => None,
                    },
                    Some(&top.u),
                    "parameters.cfd.patches.zmax".to_string(),
                ),
            };
            if p.is_none() && !u.is_some_and(no_flow) {
                bail!("{file}: `{key}` has neither a fixed pressure nor a closed velocity condition (top face {i})");
            }
            seepage.top[i] = p;
        }
        let outflow: Vec<usize> = (0..nx).filter(|&i| owner[i] == Some(out_index)).collect();
        if outflow.is_empty() {
            bail!("{file}: `parameters.head.outflow` = {outflow_part:?} selects no top face");
        }
        let p_surface = match top.parts[out_index].p {
            Some(PressureBc::FixedValue { value }) => value,
            _ => 0.0,
        };

        // The exit cell: the point the observer used (`results.exit_cell_point_m`), else
        // its `cell`, else the top cell right of the pile.
        let observers = summary
            .get("parameters.observe")
            .and_then(|v| v.as_object());
        let used = summary
            .get("results.exit_cell_point_m")
            .and_then(|c| c.as_array())
            .map(|c| c.iter().filter_map(|v| v.as_f64()).collect::<Vec<f64>>());
        let cell = used.or_else(|| {
            observers.and_then(|m| {
                m.get("exit")
                    .into_iter()
                    .chain(m.values())
                    .find(|o| o.get("kind").and_then(|k| k.as_str()) == Some("exit_gradient"))
                    .and_then(|o| o.get("cell"))
                    .and_then(|c| c.as_array())
                    .map(|c| c.iter().filter_map(|v| v.as_f64()).collect::<Vec<f64>>())
            })
        });
        let exit_cell = match cell {
            Some(c) if c.len() == 3 => {
                let f = ((c[0] - grid.origin[0]) / dx).floor();
                let i = if f.is_finite() {
                    (f.max(0.0) as usize).min(nx - 1)
                } else {
                    0
                };
                let j = (0..nz)
                    .position(|j| {
                        (c[2] - (grid.origin[2] + (j as f64 + 0.5) * dz)).abs() <= 0.5 * dz
                    })
                    .unwrap_or(nz - 1);
                (i, j)
            }
            Some(c) => bail!(
                "{file}: `parameters.observe.exit.cell` has {} entries, 3 expected",
                c.len()
            ),
            None => (pile_plane.unwrap_or(nx / 2).min(nx - 1), nz - 1),
        };
        Ok(RunModel {
            seepage,
            outflow,
            exit_cell,
            p_surface,
        })
    }

    /// Discharge and exit gradient under `law`.
    pub fn solve(&self, law: Law) -> Result<SameMesh> {
        let s = &self.seepage;
        let sol = s.solve(law)?;
        let (i, j) = self.exit_cell;
        let p_b = sol.bottom_face_pressure(s, i, j);
        let m = &s.material;
        Ok(SameMesh {
            law,
            discharge: sol.top_outflow(s, &self.outflow),
            exit_gradient: (p_b - self.p_surface) / (m.rho_w * m.g * s.dz),
            max_speed: sol.speed.iter().copied().fold(0.0, f64::max),
            iterations: sol.iterations,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn water(d: f64) -> Material {
        Material {
            rho_w: 1000.0,
            mu: 1.004e-3,
            rho_s: 2650.0,
            d,
            g: 9.81,
        }
    }

    /// The 60 × 28 mm sheet pile on an nx × nz mesh: the pile at x = 30 mm from z = 14 mm
    /// up, `p_up` on the top left of it and 0 on the right, uniform porosity n.
    fn sheet_pile(nx: usize, nz: usize, n: f64, p_up: f64, d: f64) -> (Seepage, Vec<usize>) {
        let (dx, dz) = (0.06 / nx as f64, 0.028 / nz as f64);
        let mut s = Seepage::closed(nx, nz, dx, dz, vec![n; nx * nz], water(d));
        for j in 0..nz {
            if (j as f64 + 0.5) * dz > 0.014 {
                s.closed_x[j * (nx + 1) + nx / 2] = true;
            }
        }
        for i in 0..nx {
            s.top[i] = Some(if i < nx / 2 { p_up } else { 0.0 });
        }
        (s, (nx / 2..nx).collect())
    }

    #[test]
    fn banded_cholesky_matches_nalgebra() {
        let (n, w) = (9, 3);
        let mut band = Band::new(n, w);
        let mut dense = nalgebra::DMatrix::<f64>::zeros(n, n);
        for r in 0..n {
            band.add_diag(r, 0.5 + r as f64 * 0.1);
            dense[(r, r)] += 0.5 + r as f64 * 0.1;
            for d in [1, w] {
                if r + d < n {
                    let t = 1.0 + ((r * 7 + d) % 5) as f64;
                    band.add_pair(r, r + d, t);
                    dense[(r, r)] += t;
                    dense[(r + d, r + d)] += t;
                    dense[(r, r + d)] -= t;
                    dense[(r + d, r)] -= t;
                }
            }
        }
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin() + 2.0).collect();
        let mut x = b.clone();
        band.solve(&mut x).unwrap();
        let want = dense
            .cholesky()
            .unwrap()
            .solve(&nalgebra::DVector::from_vec(b));
        for i in 0..n {
            assert!(
                (x[i] - want[i]).abs() < 1e-12 * want.amax(),
                "{i}: {} vs {}",
                x[i],
                want[i]
            );
        }
    }

    #[test]
    fn a_uniform_column_is_one_dimensional_darcy_and_ergun() {
        // Upward seepage through a uniform 3 x 10 column: fixed p at the bottom and top.
        let (nx, nz, n, d) = (3, 10, 0.45, 1.0e-3);
        let (dx, dz) = (0.002, 0.01);
        let (p_bot, p_top) = (500.0, 20.0);
        let mut s = Seepage::closed(nx, nz, dx, dz, vec![n; nx * nz], water(d));
        s.top = vec![Some(p_top); nx];
        s.bottom = vec![Some(p_bot); nx];
        let m = s.material;
        let h = nz as f64 * dz;
        let all: Vec<usize> = (0..nx).collect();
        let darcy = s.solve(Law::Darcy).unwrap();
        let k = m.permeability(n);
        let q = k * (p_bot - p_top) / (m.rho_w * m.g * h) * nx as f64 * dx;
        let got = darcy.top_outflow(&s, &all);
        assert!((got - q).abs() < 1e-12 * q, "{got} vs {q}");
        // Ergun: the uniform u* with ergun_gradient(u*) = Δp/H.
        let ergun = s.solve(Law::Ergun).unwrap();
        let u = ergun.top_outflow(&s, &all) / (nx as f64 * dx);
        let grad = soil::ergun_gradient(u, n, d, m.mu, m.rho_w);
        assert!(((grad - (p_bot - p_top) / h) / grad).abs() < 1e-7, "{grad}");
        assert!(u < q / (nx as f64 * dx) && ergun.iterations > 2);
    }

    #[test]
    fn the_uniform_sheet_pile_matches_an_independent_laplace_solve() {
        // 12 x 6, uniform k: shape factor q/(k h_L) = 0.4293 and the exit gradient
        // 0.4014 at h_L = 20.387 mm (independent SOR solve of the same geometry).
        let p_up = 200.0;
        let (s, out) = sheet_pile(12, 6, 0.45, p_up, 1.0e-3);
        let sol = s.solve(Law::Darcy).unwrap();
        let m = s.material;
        let h_l = m.head(p_up);
        let k = m.permeability(0.45);
        let shape = sol.top_outflow(&s, &out) / (k * h_l);
        assert!((shape - 0.4293).abs() < 1e-3, "shape factor {shape}");
        // What goes in comes out.
        let inflow: f64 = -(0..6).map(|i| sol.flux_z[6 * 12 + i]).sum::<f64>();
        assert!((inflow - sol.top_outflow(&s, &out)).abs() < 1e-12 * inflow);
        let i_e = sol.bottom_face_pressure(&s, 6, 5) / (m.rho_w * m.g * s.dz);
        let want = 0.4014 * h_l / 0.020387;
        assert!((i_e - want).abs() < 1e-3, "exit gradient {i_e} vs {want}");
        // Symmetry of the geometry: p(x) + p(L - x) = p_up.
        for j in 0..6 {
            for i in 0..6 {
                let (a, b) = (sol.p[j * 12 + i], sol.p[j * 12 + 11 - i]);
                assert!((a + b - p_up).abs() < 1e-9 * p_up, "({i}, {j}): {a} + {b}");
            }
        }
    }

    #[test]
    fn ergun_reduces_to_darcy_at_vanishing_speed() {
        let (s, out) = sheet_pile(12, 6, 0.47, 1e-4, 1.0e-3);
        let darcy = s.solve(Law::Darcy).unwrap();
        let ergun = s.solve(Law::Ergun).unwrap();
        let (qd, qe) = (darcy.top_outflow(&s, &out), ergun.top_outflow(&s, &out));
        assert!(((qe - qd) / qd).abs() < 1e-6, "{qe} vs {qd}");
        // At 200 Pa the inertial term takes a visible part of the discharge.
        let (s, out) = sheet_pile(12, 6, 0.47, 200.0, 1.0e-3);
        let qd = s.solve(Law::Darcy).unwrap().top_outflow(&s, &out);
        let qe = s.solve(Law::Ergun).unwrap().top_outflow(&s, &out);
        assert!(qe < 0.95 * qd && qe > 0.7 * qd, "{qe} vs {qd}");
    }
}
