//! Limits of a coupled case, checked before a run starts, and the time scales they derive.
//!
//! A case outside a limit is refused with the limit, the value and the key to change
//! (exit code 2), instead of diverging minutes into the run; `coupling.check_limits = false`
//! runs it anyway with a warning. From the initial scene binned
//! with the case's own porosity model (so n, d are the cell values the coupling uses):
//!
//! ```text
//! drag response time   τ_p = m_p / ((β/(1−n)) V_p) = ρ_p / (β/(1−n))        (Eq. 3.9)
//!     β/(1−n) of the particle's cell, slip = the inlet's interstitial velocity u*/n;
//!     the drag is held for the NDF DEM steps of a fluid step: forward Euler on
//!     dv/dt = (U − v)/τ_p is unstable for Δt_f = NDF·Δt > 2 τ_p; limit Δt_f ≤ τ_p.
//! Courant number       Co = (u*/n_min) Δt_f / Δx_inlet-axis ≤ 1             (PISO, SPEC §2.3)
//! explicit fluid drag  `cfd.drag_treatment = "explicit"`: K_sl Δt_f / n ≤ 2 (forward Euler)
//! buoyancy             every free particle denser than the fluid (a lighter bed floats)
//! cell size            Δx_a ≥ 0.8 d̄ along every axis of more than one cell (d̄ the mean
//!                      diameter of the free grains in the mesh; measured, see `derive`)
//! porosity jump        "centre": a whole particle enters a cell in one step,
//!                      δn = V_p,max / V_cell ≤ coupling.porosity_jump_limit (default 0.1);
//!                      "divided": continuous in the positions (no jump).
//! settling time        τ_s = 1/σ, σ the decay rate of the bed's slowest mode      (settling)
//!     a chain of N = H/d̄ particles of mass m̄ and contact stiffness k_n, damped by the
//!     fluid, c_f = (β/(1−n)) V_p / n per particle (1/n: the fluid a settling bed displaces
//!     flows up through it, U = −(1−n) v/n over a closed base), and by the contact dashpot
//!     between neighbours, c_d = ratio · 2√(k_n m̄/2); with λ = (π/2N)² the mode obeys
//!     m̄ σ² − (c_f + λ c_d) σ + λ k_n = 0, so σ = C/(2m̄) when underdamped
//!     (C² < 4 m̄ λ k_n, C = c_f + λ c_d) and σ = (C − √(C² − 4 m̄ λ k_n))/(2m̄) ≈ λ k_n/C
//!     when overdamped (consolidation under a viscous fluid). Measured on the 1D column:
//!     Φ < 1e-3 and R < 1e-7 after 3–17 τ_s for air, water, a 790 kg/m³ liquid and a
//!     0.1 Pa·s oil;
//!     the default `settle.max_time` is max(1 s, 40 τ_s).
//! ```
//!
//! The DEM step against the contact time (√(m/k), and the dashpot limit) is checked with the
//! scene (`case::dem`).

use nalgebra::Vector3;
use serde::Serialize;

use super::coupled::CouplingSection;
use super::CoupledCase;
use crate::coupling::porosity::sphere_volume;
use crate::coupling::{CellGrid, DragLaw, ExchangeFields, Fluid, ParticleView, PorosityModel};
use crate::dem::setup::DemSetup;
use crate::error::CaseError;

/// Time scales and dimensionless numbers of a coupled case (reported in `summary.json`,
/// `derived.coupled`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CoupledLimits {
    /// Δt_f = NDF·Δt [s].
    pub fluid_dt_s: f64,
    /// Smallest drag response time τ_p over the particles [s] (∞ without particles in the
    /// mesh).
    pub drag_response_time_s: f64,
    /// Largest Courant number of the inlet flow in the packing, (u*/n_min) Δt_f/Δx.
    pub inlet_courant: f64,
    /// Largest porosity change of a cell when one particle centre crosses a face (0 for the
    /// volume-divided model).
    pub porosity_jump: f64,
    /// Smallest initial cell porosity.
    pub min_porosity: f64,
    /// Settling time τ_s of the bed: the relaxation time of its slowest mode [s].
    pub settling_time_s: f64,
}

/// The smallest fluid cell along an axis of more than one cell, in mean grain diameters.
pub const MIN_CELL_OVER_DIAMETER: f64 = 0.8;

/// Factor between τ_c and the default maximum settling time.
pub const SETTLE_TIME_FACTOR: f64 = 40.0;

impl CoupledLimits {
    /// The default `settle.max_time`: max(1 s, 40 τ_s) [s].
    pub fn default_settle_time(&self) -> f64 {
        (SETTLE_TIME_FACTOR * self.settling_time_s).max(1.0)
    }
}

/// Derive the limits of the coupled case `cc` on the scene `setup` and refuse a case outside
/// them (unless `coupling.check_limits = false`: then the first limit broken is printed as
/// a warning). `kn` is the particle–particle contact stiffness (None: a single particle).
pub fn check(
    setup: &DemSetup,
    cc: &CoupledCase,
    kn: Option<f64>,
) -> Result<CoupledLimits, CaseError> {
    let mut broken = None;
    let limits = derive(setup, cc, kn, &mut broken)?;
    match broken {
        Some(e) if cc.coupling.check_limits => Err(e),
        Some(e) => {
            eprintln!("warning: coupling.check_limits = false, running outside a limit: {e}");
            Ok(limits)
        }
        None => Ok(limits),
    }
}

fn derive(
    setup: &DemSetup,
    cc: &CoupledCase,
    kn: Option<f64>,
    broken: &mut Option<CaseError>,
) -> Result<CoupledLimits, CaseError> {
    let mesh = &cc.mesh;
    let spacing = Vector3::from_fn(|a, _| mesh.lengths[a] / mesh.cells[a] as f64);
    let grid = CellGrid::new(
        Vector3::from_column_slice(&mesh.origin),
        spacing,
        [mesh.cells[0], mesh.cells[1], mesh.cells[2]],
        "mesh",
    )?;
    let fluid = Fluid {
        density: cc.fluid.density,
        viscosity: cc.fluid.viscosity,
    };
    let coupling: &CouplingSection = &cc.coupling;
    let cfg = coupling.config();
    let positions: Vec<Vector3<f64>> = setup.particles.iter().map(|p| p.position).collect();
    let radii: Vec<f64> = setup.particles.iter().map(|p| p.radius).collect();
    let velocities = vec![Vector3::zeros(); positions.len()];
    let view = ParticleView {
        positions: &positions,
        velocities: &velocities,
        radii: &radii,
    };
    let mut fields = ExchangeFields::new(grid.n_cells());
    cfg.porosity
        .compute(&grid, &view, cfg.porosity_floor, &mut fields.cells)
        .expect("buffers sized for the grid");
    let cells = &fields.cells;
    let min_porosity = (0..cells.n_cells())
        .filter(|&c| cells.occupied(c))
        .map(|c| cells.porosity[c])
        .fold(1.0, f64::min);
    let u_star = cc.inlet.as_ref().map_or(0.0, |i| i.superficial_velocity);
    let dt_f = coupling.ndf as f64 * setup.dt;

    // A slab one cell thick (a plane or 1D model) holds spheres no thicker than itself:
    // a thicker one puts more solid into its cells than they hold (a negative porosity,
    // clamped to the floor, and a meaningless drag).
    for a in 0..3 {
        if mesh.cells[a] != 1 {
            continue;
        }
        let thickness = mesh.lengths[a];
        let inside = |p: &&crate::dem::setup::ParticleInit| {
            (0..3).all(|b| {
                p.position[b] >= mesh.origin[b] && p.position[b] <= mesh.origin[b] + mesh.lengths[b]
            })
        };
        if let Some(p) = setup
            .particles
            .iter()
            .filter(|p| !p.fixed)
            .filter(inside)
            .find(|p| 2.0 * p.radius > thickness * (1.0 + 1e-6))
        {
            broken.get_or_insert(CaseError::invalid(
                format!("mesh.lengths[{a}]"),
                format!(
                    "the mesh is one cell ({thickness} m) thick along {}, and a sphere of \
                     diameter {} m lies in it: its volume overflows the cells; make the slab \
                     at least as thick as the largest sphere (allowed: mesh.lengths[{a}] >= {} m, \
                     with the particles' region and walls to match) or use smaller spheres",
                    ["x", "y", "z"][a],
                    2.0 * p.radius,
                    2.0 * p.radius
                ),
            ));
        }
    }

    // Cells smaller than the grains. The coupling is unresolved: a cell's porosity and
    // drag stand for the grains in it, and a cell thinner than a grain sees the grain's
    // section sweep through it as the bed moves by a fraction of a diameter, so the
    // porosity and the flow it drives change faster than the bed can settle. Measured on
    // reference/packed_bed_3d (d = 1 mm lattice): 0.8 d along z or along x and y settles
    // and loads; 0.67 d along z leaves a flow carrying 130 times the buoyant weight after
    // the 1 s of settling; 0.4 d along x and y diverges (|U| > 1e3 m/s) at 4 ms. Hence
    // cells of at least MIN_CELL_OVER_DIAMETER × the mean diameter of the free grains in
    // the mesh, along every axis of more than one cell (an axis of one cell is the slab
    // above).
    let inside = |p: &crate::dem::setup::ParticleInit| {
        (0..3).all(|b| {
            p.position[b] >= mesh.origin[b] && p.position[b] <= mesh.origin[b] + mesh.lengths[b]
        })
    };
    let (d_sum, d_count) = setup
        .particles
        .iter()
        .filter(|p| !p.fixed && inside(p))
        .fold((0.0, 0usize), |(s, n), p| (s + 2.0 * p.radius, n + 1));
    if d_count > 0 {
        let d_mean = d_sum / d_count as f64;
        if let Some(a) = (0..3)
            .filter(|&a| mesh.cells[a] > 1)
            .find(|&a| spacing[a] < MIN_CELL_OVER_DIAMETER * d_mean * (1.0 - 1e-9))
        {
            let most = (mesh.lengths[a] / (MIN_CELL_OVER_DIAMETER * d_mean) * (1.0 + 1e-9))
                .floor()
                .max(1.0);
            broken.get_or_insert(CaseError::invalid(
                format!("mesh.cells[{a}]"),
                format!(
                    "{} cells over {} m: the count exceeds the {most} that keep cells of at least {} × the mean \
                     grain diameter {:.3e} m along {} (these are {:.3e} m): the unresolved \
                     coupling needs cells holding grains, and thinner ones make the porosity \
                     and the flow swing as the bed moves (the run would not settle or would \
                     diverge); allowed: mesh.cells[{a}] <= {most} (or smaller grains)",
                    mesh.cells[a],
                    mesh.lengths[a],
                    MIN_CELL_OVER_DIAMETER,
                    d_mean,
                    ["x", "y", "z"][a],
                    spacing[a],
                ),
            ));
        }
    }

    // A bed lighter than its fluid floats: settling has no hydrostatic state to reach.
    if setup.gravity.norm() > 0.0 {
        if let Some(p) = setup
            .particles
            .iter()
            .find(|p| !p.fixed && setup.materials[p.material].density <= fluid.density)
        {
            let m = &setup.materials[p.material];
            broken.get_or_insert(CaseError::invalid(
                "fluid.density",
                format!(
                    "{} kg/m³ is not below the density of the particles of material `{}` \
                     ({} kg/m³): they float and the settling stage has no hydrostatic state \
                     to reach; use a fluid lighter than every material (allowed: \
                     fluid.density < {} kg/m³)",
                    fluid.density, m.name, m.density, m.density
                ),
            ));
        }
    }

    // Drag response time, smallest over the free particles in the mesh.
    let mut tau = f64::INFINITY;
    let mut which = None;
    let mut bos_sum = 0.0;
    let mut vol_sum = 0.0;
    for (i, p) in setup.particles.iter().enumerate() {
        if p.fixed {
            continue;
        }
        let Some(c) = grid.cell_of(&p.position) else {
            continue;
        };
        let n = cells.porosity[c];
        let d = if cells.mean_diameter[c] > 0.0 {
            cells.mean_diameter[c]
        } else {
            2.0 * p.radius
        };
        let bos = cfg.drag.beta_over_solid_fraction(n, d, u_star / n, &fluid);
        let rho_p = setup.materials[p.material].density;
        let t = rho_p / bos;
        let v = sphere_volume(p.radius);
        bos_sum += bos * v;
        vol_sum += v;
        if t < tau {
            tau = t;
            which = Some((i, n, d));
        }
    }
    if let Some((i, n, d)) = which {
        if dt_f > tau {
            let ndf_max = (tau / setup.dt).floor().max(0.0) as u64;
            let key = if coupling.ndf > 1 {
                "coupling.ndf"
            } else {
                "dem.dt"
            };
            let advice = if ndf_max >= 1 {
                format!("use coupling.ndf <= {ndf_max}")
            } else {
                format!("use dem.dt <= {tau:.3e} s with coupling.ndf = 1")
            };
            broken.get_or_insert(CaseError::invalid(
                key,
                format!(
                    "the fluid step NDF·dt = {dt_f:.3e} s (coupling.ndf = {}, dem.dt = {:e} s) \
                     exceeds the drag response time of particle {i}, m/((β/(1−n)) V_p) = \
                     {tau:.3e} s (n = {n:.3}, d = {d:.3e} m, fluid {} kg/m³, {} Pa·s): the drag \
                     is held for NDF DEM steps and is unstable above twice that time; {advice}",
                    coupling.ndf, setup.dt, fluid.density, fluid.viscosity
                ),
            ));
        }
    }

    // The explicit drag of the fluid (Ksl (Ū_p − Uᵒ) in the source): forward Euler on
    // n dU/dt = −Ksl U is unstable for Ksl Δt_f/n > 2.
    if cc.cfd.drag_treatment == crate::cfd::config::DragTreatment::Explicit {
        let worst = (0..cells.n_cells())
            .filter(|&c| cells.occupied(c))
            .map(|c| {
                let n = cells.porosity[c];
                let beta = cfg.drag.beta(n, cells.mean_diameter[c], u_star / n, &fluid);
                (beta / fluid.density * dt_f / n, c)
            })
            .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
        if worst.0 > 2.0 {
            broken.get_or_insert(CaseError::invalid(
                "cfd.drag_treatment",
                format!(
                    "the explicit fluid drag has K_sl·NDF·dt/n = {:.3} in cell {}, above the \
                     stability limit 2 of its forward-Euler treatment; use \
                     cfd.drag_treatment = \"implicit\" (the default) or a fluid step below \
                     {:.3e} s",
                    worst.0,
                    worst.1,
                    dt_f * 2.0 / worst.0
                ),
            ));
        }
    }

    // Courant number of the inlet flow along the inlet axis.
    let mut courant = 0.0;
    if let Some(inlet) = &cc.inlet {
        let face = crate::box_face::BoxFace::from_name(&inlet.patch).expect("validated patch");
        let dx = spacing[face.axis()];
        courant = u_star / min_porosity * dt_f / dx;
        if courant > 1.0 {
            broken.get_or_insert(CaseError::invalid(
                "inlet.superficial_velocity",
                format!(
                    "the Courant number of the inlet flow in the packing, (u*/n_min)·NDF·dt/Δx = \
                     ({u_star} m/s / {min_porosity:.3})·{dt_f:.3e} s / {dx:.3e} m = \
                     {courant:.3}, exceeds 1 (PISO); lower the velocity, coupling.ndf or dem.dt, \
                     or use coarser cells (mesh.cells)"
                ),
            ));
        }
    }

    // Porosity jump of centre binning.
    let porosity_jump = match cfg.porosity {
        PorosityModel::Centre => {
            let vmax = radii.iter().copied().fold(0.0, f64::max);
            sphere_volume(vmax) / grid.cell_volume()
        }
        PorosityModel::Divided => 0.0,
    };
    if porosity_jump > coupling.porosity_jump_limit {
        broken.get_or_insert(CaseError::invalid(
            "coupling.porosity",
            format!(
                "\"centre\" binning changes a cell's porosity by V_p/V_cell = {porosity_jump:.3} \
                 in one step when a particle centre crosses a face, above \
                 coupling.porosity_jump_limit = {}: the step drives a pressure spike that can \
                 make the run diverge (light liquids, gases); use coupling.porosity = \"divided\" \
                 (the default), cells at least {:.3e} m³, or raise coupling.porosity_jump_limit \
                 (at most 1) to reproduce the source's centre binning",
                coupling.porosity_jump_limit,
                sphere_volume(radii.iter().copied().fold(0.0, f64::max))
                    / coupling.porosity_jump_limit
            ),
        ));
    }

    // Settling time of the bed along gravity.
    let settling_time_s = match (kn, vol_sum > 0.0) {
        (Some(kn), true) if kn > 0.0 => {
            let g = setup.gravity;
            let up = if g.norm() > 0.0 {
                -g / g.norm()
            } else {
                Vector3::z()
            };
            let (mut lo, mut hi, mut d_sum, mut m_sum, mut n_free) =
                (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0, 0usize);
            for (i, p) in setup.particles.iter().enumerate() {
                if p.fixed {
                    continue;
                }
                let h = p.position.dot(&up);
                lo = lo.min(h - p.radius);
                hi = hi.max(h + p.radius);
                d_sum += 2.0 * p.radius;
                m_sum += setup.mass(i);
                n_free += 1;
            }
            let nf = n_free.max(1) as f64;
            let (d_mean, m_mean) = (d_sum / nf, m_sum / nf);
            let layers = ((hi - lo) / d_mean).max(1.0);
            let lambda = (std::f64::consts::PI / (2.0 * layers)).powi(2);
            // Per-particle drag coefficient (β/(1−n)) V_p over n (volume-weighted mean).
            let c_f = bos_sum / vol_sum * (vol_sum / nf) / min_porosity;
            let c_d = setup.damping.viscous_ratio * 2.0 * (kn * m_mean / 2.0).sqrt();
            let c = c_f + lambda * c_d;
            let disc = c * c - 4.0 * m_mean * lambda * kn;
            let sigma = if disc < 0.0 {
                c / (2.0 * m_mean)
            } else {
                // The smaller root, written without cancellation: 2λk/(C + √disc).
                2.0 * lambda * kn / (c + disc.sqrt())
            };
            1.0 / sigma
        }
        _ => 0.0,
    };
    Ok(CoupledLimits {
        fluid_dt_s: dt_f,
        drag_response_time_s: tau,
        inlet_courant: courant,
        porosity_jump,
        min_porosity,
        settling_time_s,
    })
}
