//! `packing`: a bed packed by upward flow against a porous top frit — the slurry packing of
//! a chromatography column (SPEC §4.5). It watches the run stage and stops it once the
//! bed is steady; at its end it reports the packed bed.
//!
//! Rows `t,bottom_pressure,bed_length,bed_bottom,bed_top,mean_speed,max_speed` every
//! `interval` steps (`packing.csv`):
//!
//! * **bottom pressure** [Pa]: the mean excess pressure of the cells at the inlet face
//!   (the zero-gradient face value; `[inlet].patch`, else the mesh face below the bed);
//! * **bed bottom / top** [m]: the mean of `z − r` over the lowest `m` free particles /
//!   of `z + r` over the highest `m`, `m` = the number of mean diameters across the mesh
//!   (about one layer), so one particle left behind does not move them; the **bed length**
//!   is their difference;
//! * **mean / max speed** [m/s]: of the free particles (in the packed bed they vibrate
//!   about fixed places, at cm/s over amplitudes of 1e-8 m under the fluid forces renewed
//!   every NDF steps, so the rest test looks at displacements).
//!
//! **Steady** (`steady_fraction`, `steady_window`, `min_time`, `rest_speed`): from
//! `min_time` on, the bottom pressure differs from its value `steady_window` earlier by at
//! most `steady_fraction` of itself and the free particles have moved over that window
//! by `rest_speed` × `steady_window` at most on average (default: `steady_fraction` of the
//! smallest diameter). With `stop = true` (default) the stage ends there.
//!
//! Results (at the stage's end): `bottom_pressure_pa`, `steady` (and `steady_time_s`),
//! `bed_length_initial_m` (at the stage's start), `bed_length_m`,
//! `bed_shortening_fraction` (1 − L/L₀), `bed_porosity` (1 − V_s/(A·L), A the mesh
//! cross-section), `ergun_pressure_drop_pa` (Ergun 1952 at the final bed's porosity and
//! length, the Sauter diameter and the inlet's u*: 150 μ(1−n)²u*/(n³d²) + 1.75 ρ(1−n)u*²/(n³d)
//! per metre), `velocity_variation_fraction` ((max − min)/mean of the interstitial axial
//! velocity U_z over the row of cells at mid-bed) and `superficial_velocity_variation_fraction`
//! (the same of n·U_z), and from the colour bands (the particles' tags, by initial height):
//! `wall_shear_layer_diameters` (the mean over both walls) with `_left`/`_right`, and
//! `wall_band_bend_diameters` (the same for the bend at the wall).
//!
//! Band interfaces: the width is cut into strips one mean diameter wide; in each strip the
//! interface between tags ≤ k and > k lies at the height below which there are as many of
//! the strip's particles as it holds of tags ≤ k (sorted by height: between that particle
//! and the next). The bend of a strip is the mean over the interfaces of its height minus
//! the interface's mean height over the strips of the middle third of the width (the core);
//! the bend at a wall is that of the strip next to it, and the shear layer reaches from the
//! wall to the first strip whose bend is below `shear_fraction` (0.1) of the wall's (in
//! mean diameters: the number of strips before it).
//!
//! Files at the end: `<name>_cross_section.csv` (`x,porosity,velocity,superficial_velocity`
//! of the mid-bed row of cells), `<name>_particles.csv` (`x,z,radius,band,z0`: the final
//! positions, band tag and initial height of the free particles) and `<name>_bands.csv`
//! (`x,bend_diameters` per strip); `<name>_bands.png` (the particles coloured by band) and
//! `<name>_pressure.png` (the cells' excess pressure with 10 equipotentials).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

use super::bed::face_cells;
use super::{
    file_name, pack, unpack, FluidView, ObserveError, Observer, ObserverState, StepView, Verdict,
};
use crate::case::observe::{PackingSpec, StageName};
use crate::cfd::BoxFace;
use crate::coupling::CellGrid;
use crate::output::{plot, RunDir, SeriesWriter};

/// Ergun pressure gradient Δp/L [Pa/m] (Ergun 1952; SPEC Eq. 6.11).
pub fn ergun_gradient(u_star: f64, n: f64, d: f64, mu: f64, rho: f64) -> f64 {
    let s = 1.0 - n;
    150.0 * mu * s * s * u_star / (n.powi(3) * d * d)
        + 1.75 * rho * s * u_star * u_star.abs() / (n.powi(3) * d)
}

/// What a checkpoint keeps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct PackingState {
    history: Vec<[f64; 2]>,
    snapshots: Vec<(f64, Vec<[f64; 3]>)>,
    initial_length: Option<f64>,
    initial_heights: Vec<f64>,
    steady_time: Option<f64>,
}

pub struct Packing {
    name: String,
    file: String,
    path: std::path::PathBuf,
    dir: std::path::PathBuf,
    spec: PackingSpec,
    writer: Option<SeriesWriter>,
    /// (t, bottom pressure) of every row.
    history: Vec<[f64; 2]>,
    /// Positions of the free particles every quarter window (the last few).
    snapshots: Vec<(f64, Vec<[f64; 3]>)>,
    initial_length: Option<f64>,
    /// Heights of the free particles at the stage's start.
    initial_heights: Vec<f64>,
    steady_time: Option<f64>,
    geometry: Option<Geometry>,
}

/// What the stage's start fixes.
#[derive(Debug, Clone)]
struct Geometry {
    free: Vec<usize>,
    inlet_cells: Vec<usize>,
    vertical: usize,
    across: usize,
    /// Mean and Sauter diameters of the free particles [m].
    mean_d: f64,
    sauter_d: f64,
    min_d: f64,
    solid_volume: f64,
    /// Cross-section normal to the vertical and width across [m², m].
    area: f64,
    width: (f64, f64),
    /// Particles per layer.
    layer: usize,
}

/// Bed bottom and top [m] along axis `a`: the mean of z − r over the lowest `m` and of
/// z + r over the highest `m` of `free`.
fn bed_span(pos: &[Vector3<f64>], radii: &[f64], free: &[usize], a: usize, m: usize) -> (f64, f64) {
    let mut lows: Vec<f64> = free.iter().map(|&i| pos[i][a] - radii[i]).collect();
    let mut highs: Vec<f64> = free.iter().map(|&i| pos[i][a] + radii[i]).collect();
    lows.sort_by(f64::total_cmp);
    highs.sort_by(|x, y| y.total_cmp(x));
    let m = m.clamp(1, free.len().max(1));
    let mean = |v: &[f64]| v.iter().take(m).sum::<f64>() / m as f64;
    (mean(&lows), mean(&highs))
}

/// Bend per strip [in units of `d`] of the band interfaces: see the module documentation.
/// `across`: the coordinate across the width, `up` the height, `band` the tag of each
/// particle; the width is [lo, hi].
pub fn band_bends(across: &[f64], up: &[f64], band: &[u32], lo: f64, hi: f64, d: f64) -> Vec<f64> {
    let strips = (((hi - lo) / d).floor() as usize).max(1);
    let w = (hi - lo) / strips as f64;
    let mut members: Vec<Vec<(f64, u32)>> = vec![Vec::new(); strips];
    for i in 0..across.len() {
        let s = (((across[i] - lo) / w).floor().max(0.0) as usize).min(strips - 1);
        members[s].push((up[i], band[i]));
    }
    let (Some(&b_lo), Some(&b_hi)) = (band.iter().min(), band.iter().max()) else {
        return vec![0.0; strips];
    };
    let interfaces: Vec<u32> = (b_lo..b_hi).collect();
    // heights[s][k]: interface k in strip s.
    let mut heights = vec![vec![f64::NAN; interfaces.len()]; strips];
    for (s, m) in members.iter_mut().enumerate() {
        m.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (k, &t) in interfaces.iter().enumerate() {
            let below = m.iter().filter(|p| p.1 <= t).count();
            if below == 0 || below >= m.len() {
                continue;
            }
            heights[s][k] = 0.5 * (m[below - 1].0 + m[below].0);
        }
    }
    let core: Vec<usize> = (0..strips)
        .filter(|&s| {
            let c = lo + (s as f64 + 0.5) * w;
            c >= lo + (hi - lo) / 3.0 && c <= lo + 2.0 * (hi - lo) / 3.0
        })
        .collect();
    let core_mean: Vec<f64> = (0..interfaces.len())
        .map(|k| {
            let v: Vec<f64> = core
                .iter()
                .map(|&s| heights[s][k])
                .filter(|h| h.is_finite())
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        })
        .collect();
    (0..strips)
        .map(|s| {
            let v: Vec<f64> = (0..interfaces.len())
                .filter(|&k| heights[s][k].is_finite() && core_mean[k].is_finite())
                .map(|k| heights[s][k] - core_mean[k])
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64 / d
        })
        .collect()
}

/// Thickness of the wall layer [strips] from the strip next to the wall (`bends` ordered
/// from the wall inwards): strips before the first whose bend is below `fraction` of the
/// wall strip's, in magnitude.
pub fn layer_thickness(bends: &[f64], fraction: f64) -> f64 {
    let Some(&b0) = bends.first() else {
        return 0.0;
    };
    let limit = fraction * b0.abs();
    bends
        .iter()
        .position(|b| b.abs() < limit || b * b0 < 0.0)
        .unwrap_or(bends.len()) as f64
}

impl Packing {
    pub fn new(name: &str, spec: &PackingSpec, out: &RunDir) -> Self {
        let file = file_name(name, &spec.file);
        Packing {
            name: name.to_string(),
            path: out.file(&file),
            dir: out.file(""),
            file,
            spec: spec.clone(),
            writer: None,
            history: Vec::new(),
            snapshots: Vec::new(),
            initial_length: None,
            initial_heights: Vec::new(),
            steady_time: None,
            geometry: None,
        }
    }

    fn err(&self, file: &str, e: std::io::Error) -> ObserveError {
        ObserveError::io(&self.name, file, e)
    }

    fn geometry(view: &StepView, grid: &CellGrid) -> Geometry {
        let case = view.run.case;
        let vertical = view.run.vertical;
        let inlet = case
            .coupled
            .as_ref()
            .and_then(|c| c.inlet.as_ref())
            .and_then(|i| BoxFace::from_name(&i.patch))
            .unwrap_or_else(|| BoxFace::of_axis(vertical, case.dem.gravity[vertical] > 0.0));
        let ext = |k: usize| grid.spacing[k] * grid.dims[k] as f64;
        let (a, b) = match vertical {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        let across = if ext(b) > ext(a) { b } else { a };
        let free: Vec<usize> = (0..case.dem.particles.len())
            .filter(|&i| !case.dem.particles[i].fixed)
            .collect();
        let d: Vec<f64> = free
            .iter()
            .map(|&i| 2.0 * case.dem.particles[i].radius)
            .collect();
        let nf = d.len().max(1) as f64;
        let mean_d = d.iter().sum::<f64>() / nf;
        let sauter_d =
            d.iter().map(|x| x.powi(3)).sum::<f64>() / d.iter().map(|x| x * x).sum::<f64>();
        let min_d = d.iter().cloned().fold(f64::INFINITY, f64::min);
        let solid_volume = d
            .iter()
            .map(|x| std::f64::consts::PI * x.powi(3) / 6.0)
            .sum();
        let area = ext(a) * ext(b);
        let lo = grid.origin[across];
        Geometry {
            free,
            inlet_cells: face_cells(grid, inlet),
            vertical,
            across,
            mean_d,
            sauter_d,
            min_d,
            solid_volume,
            area,
            width: (lo, lo + ext(across)),
            layer: (ext(across) / mean_d).round().max(1.0) as usize,
        }
    }

    /// [bottom pressure, bed length, bed bottom, bed top, mean speed, max speed].
    fn measure(g: &Geometry, view: &StepView, f: &FluidView) -> [f64; 6] {
        let p = g.inlet_cells.iter().map(|&c| f.pressure[c]).sum::<f64>()
            / g.inlet_cells.len().max(1) as f64;
        let (lo, hi) = bed_span(
            view.dem.positions(),
            view.dem.radii(),
            &g.free,
            g.vertical,
            g.layer,
        );
        let v = view.dem.velocities();
        let max = g.free.iter().map(|&i| v[i].norm()).fold(0.0, f64::max);
        let mean = g.free.iter().map(|&i| v[i].norm()).sum::<f64>() / g.free.len().max(1) as f64;
        [p, hi - lo, lo, hi, mean, max]
    }

    fn rest_speed(&self, g: &Geometry) -> f64 {
        self.spec
            .rest_speed
            .unwrap_or(self.spec.steady_fraction * g.min_d / self.spec.steady_window)
    }

    /// Whether the bed is steady at stage time `t` with bottom pressure `p`, and keep the
    /// position snapshots.
    fn is_steady(&mut self, t: f64, p: f64, view: &StepView, g: &Geometry) -> bool {
        let window = self.spec.steady_window;
        let pos = view.dem.positions();
        if self
            .snapshots
            .last()
            .map_or(true, |s| t - s.0 >= 0.25 * window * (1.0 - 1e-9))
        {
            self.snapshots
                .push((t, g.free.iter().map(|&i| pos[i].into()).collect()));
            // Keep what reaches one window back.
            while self.snapshots.len() > 2 && self.snapshots[1].0 <= t - window {
                self.snapshots.remove(0);
            }
        }
        if t < self.spec.min_time {
            return false;
        }
        let before = t - window;
        let Some(old) = self.history.iter().rev().find(|r| r[0] <= before) else {
            return false;
        };
        if (p - old[1]).abs() > self.spec.steady_fraction * p.abs() {
            return false;
        }
        let Some(snap) = self.snapshots.iter().rev().find(|s| s.0 <= before) else {
            return false;
        };
        let moved = g
            .free
            .iter()
            .zip(&snap.1)
            .map(|(&i, q)| (pos[i] - Vector3::from(*q)).norm())
            .sum::<f64>()
            / g.free.len().max(1) as f64;
        moved <= self.rest_speed(g) * window
    }

    fn write_files(
        &self,
        g: &Geometry,
        view: &StepView,
        f: &FluidView,
        mid: f64,
    ) -> Result<Vec<f64>, ObserveError> {
        let grid = f.grid;
        // The mid-bed row of cells.
        let k = (((mid - grid.origin[g.vertical]) / grid.spacing[g.vertical])
            .floor()
            .max(0.0) as usize)
            .min(grid.dims[g.vertical] - 1);
        let mut row: Vec<(f64, f64, f64)> = Vec::new();
        for c in 0..grid.dims.iter().product::<usize>() {
            if grid.ijk(c)[g.vertical] == k {
                let x = grid.centre(c)[g.across];
                row.push((x, f.porosity[c], f.velocity[c][g.vertical]));
            }
        }
        row.sort_by(|a, b| a.0.total_cmp(&b.0));
        let file = format!("{}_cross_section.csv", self.name);
        let mut w = SeriesWriter::start(
            &self.dir.join(&file),
            &["x", "porosity", "velocity", "superficial_velocity"],
            false,
        )
        .map_err(|e| self.err(&file, e))?;
        for &(x, n, u) in &row {
            w.row(&[x, n, u, n * u]).map_err(|e| self.err(&file, e))?;
        }
        w.finish().map_err(|e| self.err(&file, e))?;
        let variation = |v: Vec<f64>| {
            let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
            let max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let min = v.iter().cloned().fold(f64::INFINITY, f64::min);
            (max - min) / mean.abs()
        };
        let pos = view.dem.positions();
        let tags: Vec<u32> = g
            .free
            .iter()
            .map(|&i| view.run.case.dem.particles[i].tag)
            .collect();
        let file = format!("{}_particles.csv", self.name);
        let mut w = SeriesWriter::start(
            &self.dir.join(&file),
            &["x", "z", "radius", "band", "z0"],
            false,
        )
        .map_err(|e| self.err(&file, e))?;
        let radii = view.dem.radii();
        for (j, &i) in g.free.iter().enumerate() {
            let z0 = self.initial_heights.get(j).copied().unwrap_or(f64::NAN);
            w.row(&[
                pos[i][g.across],
                pos[i][g.vertical],
                radii[i],
                tags[j] as f64,
                z0,
            ])
            .map_err(|e| self.err(&file, e))?;
        }
        w.finish().map_err(|e| self.err(&file, e))?;
        let across: Vec<f64> = g.free.iter().map(|&i| pos[i][g.across]).collect();
        let up: Vec<f64> = g.free.iter().map(|&i| pos[i][g.vertical]).collect();
        let bends = band_bends(&across, &up, &tags, g.width.0, g.width.1, g.mean_d);
        let file = format!("{}_bands.csv", self.name);
        let mut w = SeriesWriter::start(&self.dir.join(&file), &["x", "bend_diameters"], false)
            .map_err(|e| self.err(&file, e))?;
        let ws = (g.width.1 - g.width.0) / bends.len().max(1) as f64;
        for (s, b) in bends.iter().enumerate() {
            w.row(&[g.width.0 + (s as f64 + 0.5) * ws, *b])
                .map_err(|e| self.err(&file, e))?;
        }
        w.finish().map_err(|e| self.err(&file, e))?;
        // The pictures: the final colour bands, and the pressure field with its
        // equipotentials (a plane mesh: the cells across × up, the first of the third axis).
        let discs: Vec<(f64, f64, f64, u32)> = g
            .free
            .iter()
            .zip(&tags)
            .map(|(&i, &t)| (pos[i][g.across], pos[i][g.vertical], radii[i], t))
            .collect();
        let (z0, z1) = (
            grid.origin[g.vertical],
            grid.origin[g.vertical] + grid.spacing[g.vertical] * grid.dims[g.vertical] as f64,
        );
        let png = |file: &str, r: Result<(), plot::PlotError>| {
            r.map_err(|e| self.err(file, std::io::Error::other(e.to_string())))
        };
        let file = format!("{}_bands.png", self.name);
        png(
            &file,
            plot::bands_plot(
                &self.dir.join(&file),
                &format!("colour bands at t = {:.4} s", view.t),
                &discs,
                g.width,
                (z0, z1),
            ),
        )?;
        let (nx, nz) = (grid.dims[g.across], grid.dims[g.vertical]);
        let mut field = vec![0.0; nx * nz];
        for c in 0..grid.dims.iter().product::<usize>() {
            let ijk = grid.ijk(c);
            if (0..3).all(|a| a == g.across || a == g.vertical || ijk[a] == 0) {
                field[ijk[g.across] + nx * ijk[g.vertical]] = f.pressure[c];
            }
        }
        let file = format!("{}_pressure.png", self.name);
        png(
            &file,
            plot::field_plot(
                &self.dir.join(&file),
                &format!("excess pressure, 10 equipotentials, t = {:.4} s", view.t),
                &field,
                (nx, nz),
                g.width,
                (z0, z1),
                10,
            ),
        )?;
        let mut out = vec![
            variation(row.iter().map(|r| r.2).collect()),
            variation(row.iter().map(|r| r.1 * r.2).collect()),
        ];
        let left: Vec<f64> = bends.clone();
        let right: Vec<f64> = bends.iter().rev().cloned().collect();
        let th = |b: &[f64]| layer_thickness(b, self.spec.shear_fraction) * ws / g.mean_d;
        out.extend([
            th(&left),
            th(&right),
            left.first().copied().unwrap_or(0.0),
            right.first().copied().unwrap_or(0.0),
        ]);
        Ok(out)
    }
}

impl Observer for Packing {
    fn stage(&self) -> StageName {
        StageName::Run
    }

    fn start(&mut self, view: &StepView) -> Result<(), ObserveError> {
        if let Some(f) = &view.fluid {
            let g = Self::geometry(view, f.grid);
            let m = Self::measure(&g, view, f);
            if !view.stage.resumed {
                self.initial_length = Some(m[1]);
                let pos = view.dem.positions();
                self.initial_heights = g.free.iter().map(|&i| pos[i][g.vertical]).collect();
            }
            self.geometry = Some(g);
        }
        let header = [
            "t",
            "bottom_pressure",
            "bed_length",
            "bed_bottom",
            "bed_top",
            "mean_speed",
            "max_speed",
        ];
        self.writer = Some(
            SeriesWriter::start(&self.path, &header, view.stage.resumed)
                .map_err(|e| self.err(&self.file.clone(), e))?,
        );
        Ok(())
    }

    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError> {
        if view.step % self.spec.interval != 0 {
            return Ok(Verdict::Continue);
        }
        let (Some(f), Some(g)) = (&view.fluid, &self.geometry) else {
            return Ok(Verdict::Continue);
        };
        let m = Self::measure(g, view, f);
        let g = g.clone();
        let steady = self.is_steady(view.t, m[0], view, &g) && self.steady_time.is_none();
        self.history.push([view.t, m[0]]);
        if let Some(w) = self.writer.as_mut() {
            w.row(&[view.t, m[0], m[1], m[2], m[3], m[4], m[5]])
                .map_err(|e| ObserveError::io(&self.name, &self.file, e))?;
        }
        if steady {
            self.steady_time = Some(view.t);
            if self.spec.stop {
                return Ok(Verdict::Stop(format!(
                    "{}: steady at t = {:.4e} s (bottom pressure {:.4e} Pa, mean particle speed {:.2e} m/s)",
                    self.name, view.t, m[0], m[4]
                )));
            }
        }
        Ok(Verdict::Continue)
    }

    fn save(&self) -> Result<ObserverState, ObserveError> {
        pack(
            &self.name,
            &PackingState {
                history: self.history.clone(),
                snapshots: self.snapshots.clone(),
                initial_length: self.initial_length,
                initial_heights: self.initial_heights.clone(),
                steady_time: self.steady_time,
            },
        )
    }

    fn restore(&mut self, _view: &StepView, state: &[u8]) -> Result<(), ObserveError> {
        let s: PackingState = unpack(&self.name, state)?;
        self.history = s.history;
        self.snapshots = s.snapshots;
        self.initial_length = s.initial_length;
        self.initial_heights = s.initial_heights;
        self.steady_time = s.steady_time;
        Ok(())
    }

    fn finish(
        &mut self,
        view: &StepView,
        results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError> {
        if let Some(w) = self.writer.take() {
            w.finish().map_err(|e| self.err(&self.file.clone(), e))?;
        }
        let (Some(f), Some(g)) = (&view.fluid, self.geometry.clone()) else {
            return Ok(());
        };
        let m = Self::measure(&g, view, f);
        let (p, length) = (m[0], m[1]);
        let l0 = self.initial_length.unwrap_or(length);
        let n = 1.0 - g.solid_volume / (g.area * length);
        let cc = view.run.case.coupled.as_ref();
        let u = cc
            .and_then(|c| c.inlet.as_ref())
            .map_or(0.0, |i| i.velocity_at(view.t));
        let (mu, rho) = cc.map_or((0.0, 0.0), |c| (c.fluid.viscosity, c.fluid.density));
        let ergun = ergun_gradient(u, n, g.sauter_d, mu, rho) * length;
        let mid = 0.5 * (m[2] + m[3]);
        let v = self.write_files(&g, view, f, mid)?;
        let r = |k: &str, x: Value| (k.to_string(), x);
        for (k, x) in [
            r("bottom_pressure_pa", json!(p)),
            r("steady", json!(self.steady_time.is_some())),
            r("steady_time_s", json!(self.steady_time)),
            r("bed_length_initial_m", json!(l0)),
            r("bed_length_m", json!(length)),
            r("bed_shortening_fraction", json!(1.0 - length / l0)),
            r("bed_porosity", json!(n)),
            r("ergun_pressure_drop_pa", json!(ergun)),
            r("ergun_diameter_m", json!(g.sauter_d)),
            r("mid_bed_height_m", json!(mid)),
            r("velocity_variation_fraction", json!(v[0])),
            r("superficial_velocity_variation_fraction", json!(v[1])),
            r("wall_shear_layer_diameters", json!(0.5 * (v[2] + v[3]))),
            r("wall_shear_layer_diameters_left", json!(v[2])),
            r("wall_shear_layer_diameters_right", json!(v[3])),
            r("wall_band_bend_diameters", json!(0.5 * (v[4] + v[5]))),
            r("wall_band_bend_diameters_left", json!(v[4])),
            r("wall_band_bend_diameters_right", json!(v[5])),
        ] {
            results.insert(k, x);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_bands_do_not_bend_and_lagging_walls_do() {
        // 25 strips x 100 rows of unit disks, 10 bands of 10 rows.
        let (mut x, mut z, mut b) = (Vec::new(), Vec::new(), Vec::new());
        for row in 0..100 {
            for s in 0..25 {
                x.push(s as f64 + 0.5);
                z.push(row as f64);
                b.push((row / 10) as u32);
            }
        }
        let flat = band_bends(&x, &z, &b, 0.0, 25.0, 1.0);
        assert!(flat.iter().all(|v| v.abs() < 1e-12), "{flat:?}");
        // The three strips next to each wall lag by 2, 1 and 0.5 rows.
        let lag = |s: usize| match s.min(24 - s) {
            0 => 2.0,
            1 => 1.0,
            2 => 0.5,
            _ => 0.0,
        };
        let z2: Vec<f64> = z
            .iter()
            .zip(&x)
            .map(|(z, x)| z - lag(*x as usize))
            .collect();
        let bent = band_bends(&x, &z2, &b, 0.0, 25.0, 1.0);
        assert!(
            (bent[0] + 2.0).abs() < 1e-12 && (bent[24] + 2.0).abs() < 1e-12,
            "{bent:?}"
        );
        assert_eq!(layer_thickness(&bent, 0.1), 3.0);
        assert_eq!(layer_thickness(&bent, 0.3), 2.0);
        let right: Vec<f64> = bent.iter().rev().cloned().collect();
        assert_eq!(layer_thickness(&right, 0.1), 3.0);
    }

    #[test]
    fn ergun_matches_the_sanity_check_of_spec_4_5() {
        // SPEC §4.5 [C]: 0.22 m of 0.975 mm grains at 2 m/s in methanol: 0.76-1.0e7 Pa for
        // n = 0.45-0.42.
        let dp = |n: f64| ergun_gradient(2.0, n, 0.975e-3, 5.44e-4, 789.1) * 0.22;
        assert!((dp(0.45) / 0.76e7 - 1.0).abs() < 0.03, "{}", dp(0.45));
        assert!((dp(0.42) / 1.0e7 - 1.0).abs() < 0.03, "{}", dp(0.42));
    }
}
